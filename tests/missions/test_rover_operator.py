"""The reactive rover operator leaves room for its own gestures' length and a Stop's latency."""

from dataclasses import replace
from pathlib import Path

import pytest

from simgesture.envs.modes import DriveMode
from simgesture.missions.mission_view import MissionView
from simgesture.missions.operators import ReactiveOperator
from simgesture.missions.scenario import load_scenario
from simgesture.vocabulary import Gesture

SLALOM = Path(__file__).parents[2] / "scenarios" / "rover_slalom.toml"
CONE = (5.0, -0.5)  # cone_1


@pytest.fixture
def operator() -> ReactiveOperator:
    return ReactiveOperator(load_scenario(SLALOM))


def facing_the_cone(
    gap: float, moving: str, speed: float, scale: float = 1.0, offset: float = 0.0
) -> MissionView:
    """The rover ``gap`` m short of cone_1 (``offset`` m to its right), heading +x at it, on
    the way to a target beyond it."""
    return MissionView(
        time=50.0,
        position=(CONE[0] - gap, CONE[1] - offset, 0.08),
        yaw=0.0,
        speed=speed,
        yaw_rate=0.0,
        mode=DriveMode.ENABLED,
        armed=True,
        target=(CONE[0] + 4.0, CONE[1], 0.2),
        target_radius=0.8,
        photo_pending=False,
        finished=False,
        moving_command=moving,
        speed_scale=scale,
    )


def test_a_cone_within_one_more_straight_stops_the_rover_before_it_is_close(operator):
    # 3 m at cruise: past the 2 m a Stop needs, within what another Straight would drive.
    assert operator.plan(facing_the_cone(3.0, "forward", 0.8)) is Gesture.STOP


def test_from_a_standstill_it_creeps_toward_a_cone_then_turns_away_from_it(operator):
    assert operator.plan(facing_the_cone(3.0, "hold", 0.0)) is Gesture.SLOW_DOWN
    crawling = facing_the_cone(1.0, "hold", 0.0, scale=0.25, offset=0.2)  # cone on the left
    assert operator.plan(crawling) is Gesture.RIGHT


def test_a_clear_road_is_driven_at_full_speed(operator):
    beside = facing_the_cone(3.0, "hold", 0.0, offset=-1.5)  # the cone is 1.5 m to the right
    beside = replace(beside, target=(CONE[0] + 4.0, CONE[1] + 1.5, 0.2))
    assert operator.plan(beside) is Gesture.STRAIGHT


def test_it_learns_that_its_gestures_are_slow_and_looks_further_ahead(operator):
    creeping = facing_the_cone(1.9, "hold", 0.0, scale=0.25, offset=0.1)  # 0.2 m/s
    far = replace(
        creeping, position=(CONE[0] - 1.9, 3.0, 0.08), target=(CONE[0] + 4.0, 3.0, 0.2)
    )  # a clear lane, to time that Straight
    assert operator.plan(far) is Gesture.STRAIGHT
    # The next choice comes 8 s later (reaction time 0.8 s): that Straight took 7.2 s.
    later = replace(creeping, time=creeping.time + 8.0)
    assert operator.plan(later) is Gesture.RIGHT  # 1.9 m is now too close


def test_at_the_fence_it_turns_toward_the_target_rather_than_push_into_it(operator):
    # The slalom's fence is at x = 13.5 (the commander stops the rover 0.5 m inside it); the
    # goal (12.5, 1.5) is 0.5 rad to the left: too little for a turn gesture in open ground.
    at_fence = MissionView(
        time=50.0,
        position=(13.0, 0.3, 0.08),
        yaw=1.45,
        speed=0.0,
        yaw_rate=0.0,
        mode=DriveMode.ENABLED,
        armed=True,
        target=(12.5, 1.5, 0.2),
        target_radius=0.8,
        photo_pending=False,
        finished=False,
        moving_command="hold",
        speed_scale=0.25,
    )
    assert operator.plan(at_fence) is Gesture.LEFT


def test_a_running_rover_does_not_look_landed_to_an_operator_who_asked_it_to_cut():
    # The modes are IntEnums and DriveMode.ENABLED == FlightMode.LANDED == 1: the operator
    # must tell them apart by identity, or an armed, driving rover would look cut.
    from simgesture.missions.persistence import shows
    from simgesture.vocabulary import Command

    driving = facing_the_cone(3.0, "forward", 0.8)
    assert not shows(Command.CUT, driving, driving)
    assert shows(Command.CUT, driving, replace(driving, mode=DriveMode.DISABLED, armed=False))
