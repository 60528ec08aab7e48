"""The command state machine: safety rules, policies and set-points."""

import math

import pytest

from simgesture.envs.modes import DriveMode, FlightMode
from simgesture.envs.world import Geofence
from simgesture.teleop.commander import (
    Commander,
    CommanderSettings,
    Policy,
    Request,
    VehicleState,
)
from simgesture.vocabulary import COMMAND_TABLE, Gesture, Vehicle

FLYING = VehicleState((0.0, 0.0, 1.5), 0.0, FlightMode.FLYING, airborne=True, armed=True)
LANDED = VehicleState((0.0, 0.0, 0.09), 0.0, FlightMode.LANDED, airborne=False, armed=True)
DISARMED = VehicleState((0.0, 0.0, 0.09), 0.0, FlightMode.DISARMED, airborne=False, armed=False)
ROVER_ON = VehicleState((0.0, 0.0, 0.08), 0.0, DriveMode.ENABLED, airborne=False, armed=True)


def settle(commander, vehicle, seconds=3.0, dt=0.01):
    for _ in range(round(seconds / dt)):
        action = commander.setpoint(vehicle, dt)
    return action


def test_the_vehicle_is_a_vehicle_or_its_name_and_another_is_a_clear_error():
    assert Commander("rover").vehicle is Vehicle.ROVER
    assert Commander(Vehicle.QUADROTOR).table is COMMAND_TABLE["quadrotor"]
    with pytest.raises(ValueError, match="unknown vehicle 'boat'"):
        Commander("boat")


def test_a_mission_s_vocabulary_is_all_the_commander_obeys():
    phone = CommanderSettings(vocabulary=("Engine Start Left", "Up", "Cut Engine Left"))
    c = Commander("quadrotor", phone)
    assert c.on_gesture(0.0, Gesture.ENGINE_START_LEFT, DISARMED)[1] == [
        Request.ARM,
        Request.TAKEOFF,
    ]
    events, requests = c.on_gesture(1.0, Gesture.LEFT, FLYING)  # a phone's weak gesture
    assert requests == [] and events[0].kind == "rejected"
    assert events[0].reason == "Left is not in this mission's vocabulary"
    assert c.on_gesture(2.0, Gesture.UP, FLYING)[0][0].kind == "accepted"


def test_cut_engine_in_the_air_lands_first_and_disarms_only_on_touchdown():
    c = Commander("quadrotor")
    events, requests = c.on_gesture(1.0, Gesture.CUT_ENGINE_LEFT, FLYING)
    assert requests == [Request.LAND] and Request.DISARM not in requests
    assert "landing first" in events[0].reason
    # Still in the air: no disarm, whatever the clock says.
    assert Request.DISARM not in c.tick(2.0, FLYING, 2.0, None)[1]
    _, requests = c.tick(3.0, LANDED, 3.0, None)
    assert requests == [Request.DISARM]
    assert c.tick(3.1, LANDED, 3.1, None)[1] == []  # once


def test_cut_engine_on_the_ground_disarms_at_once():
    assert Commander("quadrotor").on_gesture(0.0, Gesture.CUT_ENGINE_RIGHT, LANDED)[1] == [
        Request.DISARM
    ]


def test_engine_start_arms_and_takes_off_unless_already_started():
    c = Commander("quadrotor")
    assert c.on_gesture(0.0, Gesture.ENGINE_START_LEFT, DISARMED)[1] == [
        Request.ARM,
        Request.TAKEOFF,
    ]
    events, requests = c.on_gesture(1.0, Gesture.ENGINE_START_RIGHT, FLYING)
    assert requests == [] and events[0].kind == "ignored"


def test_brake_latch_holds_against_every_motion_gesture_until_released():
    c = Commander("quadrotor")
    c.on_gesture(0.0, Gesture.STRAIGHT, FLYING)
    c.on_gesture(1.0, Gesture.BRAKE, FLYING)
    assert c.motion is None and c.brake_latched
    for i, gesture in enumerate(
        (Gesture.STRAIGHT, Gesture.LEFT, Gesture.UP, Gesture.COME_CLOSE, Gesture.FOLLOW)
    ):
        events, _ = c.on_gesture(2.0 + i, gesture, FLYING)
        assert events[0].kind == "rejected" and "brake latched" in events[0].reason
    assert settle(c, FLYING) == [0.0, 0.0, 0.0, 0.0]
    c.on_gesture(9.0, Gesture.RELEASE_BRAKE, FLYING)
    assert c.on_gesture(10.0, Gesture.STRAIGHT, FLYING)[0][0].kind == "accepted"


def test_rover_brake_locks_and_releases_the_wheels():
    c = Commander("rover")
    assert c.on_gesture(0.0, Gesture.BRAKE, ROVER_ON)[1] == [Request.BRAKE_ON]
    assert c.on_gesture(1.0, Gesture.RELEASE_BRAKE, ROVER_ON)[1] == [Request.BRAKE_OFF]


def test_up_and_down_are_rejected_and_logged_on_the_rover():
    c = Commander("rover")
    for gesture in (Gesture.UP, Gesture.DOWN):
        events, requests = c.on_gesture(0.0, gesture, ROVER_ON)
        assert requests == [] and events[0].kind == "rejected"
        assert "not applicable to the rover" in events[0].reason


def test_watchdog_holds_the_vehicle_when_verdicts_stop():
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED))
    c.on_gesture(0.0, Gesture.STRAIGHT, FLYING)
    assert settle(c, FLYING)[0] > 0.7
    events, _ = c.tick(5.0, FLYING, last_verdict=3.0, sensing_lost=None)
    assert c.motion is None and events[0].kind == "safety" and "no verdict" in events[0].reason
    assert settle(c, FLYING)[0] == 0.0


def test_lost_sensing_holds_at_once_refuses_gestures_and_resumes_when_back():
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED))
    c.on_gesture(0.0, Gesture.STRAIGHT, FLYING)
    assert settle(c, FLYING)[0] > 0.7
    events, requests = c.tick(5.0, FLYING, 5.0, sensing_lost="no sensor stream is live")
    assert [e.command for e in events] == ["hold"] and requests == []
    assert "sensing lost: no sensor stream is live" in events[0].reason
    assert c.motion is None and settle(c, FLYING)[0] == 0.0  # hovering in place
    events, _ = c.on_gesture(5.5, Gesture.STRAIGHT, FLYING)
    assert events[0].kind == "rejected" and "sensing lost" in events[0].reason
    assert c.motion is None
    assert c.tick(6.0, FLYING, 6.0, "still lost") == ([], [])  # one hold event, not one a step
    events, _ = c.tick(7.0, FLYING, 7.0, sensing_lost=None)
    assert [e.command for e in events] == ["resume"] and "after 2.0 s" in events[0].reason
    assert c.on_gesture(7.1, Gesture.STRAIGHT, FLYING)[0][0].kind == "accepted"


def test_the_quadrotor_lands_after_land_after_s_without_sensing_and_disarms_on_touchdown():
    c = Commander("quadrotor", CommanderSettings(land_after_s=10.0))
    c.tick(0.0, FLYING, 0.0, "lost")
    assert c.tick(9.9, FLYING, 9.9, "lost") == ([], [])
    events, requests = c.tick(10.0, FLYING, 10.0, "lost")
    assert requests == [Request.LAND] and events[0].command == "land"
    assert c.tick(10.1, FLYING, 10.1, "lost")[1] == []  # asked once
    _, requests = c.tick(14.0, LANDED, 14.0, "lost")
    assert requests == [Request.DISARM]  # so that Engine Start takes off again once back


def test_the_rover_stops_without_sensing_and_never_lands():
    c = Commander("rover", CommanderSettings(policy=Policy.LATCHED))
    c.on_gesture(0.0, Gesture.STRAIGHT, ROVER_ON)
    assert settle(c, ROVER_ON)[0] > 0.1
    c.tick(1.0, ROVER_ON, 1.0, "lost")
    assert settle(c, ROVER_ON)[0] == 0.0
    assert c.tick(60.0, ROVER_ON, 60.0, "lost")[1] == []


def test_momentary_motion_decays_to_hold_and_latched_motion_persists():
    momentary = Commander("quadrotor", CommanderSettings(momentary_timeout_s=2.0))
    latched = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED))
    for c in (momentary, latched):
        c.on_gesture(0.0, Gesture.STRAIGHT, FLYING)
        c.tick(1.0, FLYING, 1.0, None)
        assert c.motion is not None
        c.tick(3.0, FLYING, 3.0, None)
    assert momentary.motion is None and latched.motion is not None
    latched.on_gesture(4.0, Gesture.STOP, FLYING)
    assert latched.motion is None


def test_slow_down_halves_the_speed_with_a_floor_and_cancel_undoes_it():
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED))
    for _ in range(4):
        c.on_gesture(0.0, Gesture.SLOW_DOWN, FLYING)
    assert c.speed_scale == 0.25
    c.on_gesture(1.0, Gesture.STRAIGHT, FLYING)
    assert settle(c, FLYING)[0] == pytest.approx(0.8 * 0.25)
    c.on_gesture(2.0, Gesture.SLOW_DOWN, FLYING)
    c.on_gesture(3.0, Gesture.NEGATIVE, FLYING)
    assert c.speed_scale == 0.25 and c.motion is None


def test_setpoints_are_rate_limited():
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED, accel_limit=1.0))
    c.on_gesture(0.0, Gesture.STRAIGHT, FLYING)
    first = c.setpoint(FLYING, 0.1)
    assert first[0] == pytest.approx(0.1)  # 1 m/s^2 for 0.1 s


def test_geofence_clamps_outward_motion():
    fence = Geofence((-5.0, -5.0, 0.0), (5.0, 5.0, 3.0))
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED), geofence=fence)
    at_edge = VehicleState((4.8, 0.0, 1.5), 0.0, FlightMode.FLYING, True, True)
    c.on_gesture(0.0, Gesture.STRAIGHT, at_edge)
    assert settle(c, at_edge)[0] == 0.0
    c.on_gesture(1.0, Gesture.UP, FLYING)
    ceiling = VehicleState((0.0, 0.0, 2.8), 0.0, FlightMode.FLYING, True, True)
    assert settle(c, ceiling)[2] == 0.0


def test_come_close_stops_at_the_standoff_distance():
    c = Commander(
        "quadrotor", CommanderSettings(policy=Policy.LATCHED, standoff=2.5), operator_xy=(0.0, 0.0)
    )
    far = VehicleState((6.0, 0.0, 1.5), math.pi / 2, FlightMode.FLYING, True, True)
    near = VehicleState((2.4, 0.0, 1.5), math.pi / 2, FlightMode.FLYING, True, True)
    c.on_gesture(0.0, Gesture.COME_CLOSE, far)
    toward = settle(c, far)
    assert toward[0] < -0.5 and abs(toward[1]) < 1e-9  # world -x, toward the operator
    assert all(abs(v) < 1e-9 for v in settle(c, near)[:3])


@pytest.mark.parametrize("gesture", [Gesture.MOVE_AWAY, Gesture.FOLLOW], ids=lambda g: g.label)
def test_the_rover_backs_off_by_turning_away_and_driving_forward(gesture):
    # 2 m east of the operator: Move Away, and Follow (closer than its 3 m), open the gap
    c = Commander("rover", CommanderSettings(policy=Policy.LATCHED), operator_xy=(0.0, 0.0))
    facing_away = VehicleState((2.0, 0.0, 0.08), 0.0, DriveMode.ENABLED, False, True)
    c.on_gesture(0.0, gesture, facing_away)
    v, omega = settle(c, facing_away)
    assert v > 0.1 and abs(omega) < 1e-9  # forward, east: away from the operator
    c = Commander("rover", CommanderSettings(policy=Policy.LATCHED), operator_xy=(0.0, 0.0))
    facing_them = VehicleState((2.0, 0.0, 0.08), math.pi, DriveMode.ENABLED, False, True)
    c.on_gesture(0.0, gesture, facing_them)
    v, omega = settle(c, facing_them)
    assert abs(v) < 1e-9 and abs(omega) > 0.1  # it turns round first, never closes in


def test_motion_is_rejected_until_the_vehicle_flies():
    c = Commander("quadrotor")
    events, _ = c.on_gesture(0.0, Gesture.STRAIGHT, LANDED)
    assert events[0].kind == "rejected" and "not flying" in events[0].reason
