"""Operators decide which gesture to perform next; the synthetic operator then performs it.

``ScriptedOperator`` follows a timeline. ``ReactiveOperator`` looks at the vehicle and the
mission's goals as a person would: start the engine, turn toward the next waypoint, go straight,
climb or descend to the cruise altitude, stop when there (early enough for the recognition
latency it has learnt to expect), photograph targets once they are in view, correct a wrong
motion, and land or stop at the end.

Both insist as people do (``persistence``): a gesture the vehicle visibly did not answer is
repeated after a moment's patience, each repeat larger and/or slower, a bounded number of
times in a row; an answer brings the next performance back to normal. The reactive operator
also corrects what the vehicle does unasked (``ReactiveOperator.correction``). Both judge only
from ``MissionView``, never from the recogniser.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from simgesture.envs.modes import FlightMode, mode_in
from simgesture.missions.mission_view import MissionView
from simgesture.missions.persistence import HAZARDS, Performance, persistence_for
from simgesture.missions.scenario import Scenario
from simgesture.rotation import wrap_angle
from simgesture.vocabulary import COMMAND_TABLE, MOTIONS, Command, Gesture, Vehicle

if TYPE_CHECKING:
    from simgesture.streams.live import SyntheticSource

LOOK_S = 0.25  # s between the operator's looks at the vehicle while performing
IDLE_LOOK_S = 0.25  # s before an operator with nothing to do looks again

ROVER_HALF_WIDTH = 0.2  # m, chassis half-length (the wider of its half-extents)
ROVER_STOP_LATENCY_S = 2.0  # s from starting a Stop until it is decided and obeyed
ROVER_SETTLED_YAW_RATE = 0.05  # rad/s
ROVER_FINE_HEADING = 0.25  # rad: the finest heading correction worth a turn gesture
ROVER_CLEARANCE = 0.55  # m between an obstacle's edge and the rover's path: half its
# length plus a margin for the turn-in-place steering


class Performer:
    """An operator and the synthetic body that performs its choices: each control step
    (``step``) it watches the vehicle while busy and, once free, chooses and performs the
    next gesture after its reaction time."""

    def __init__(
        self,
        operator: ScriptedOperator | ReactiveOperator,
        source: SyntheticSource,
        reaction_s: float,
    ) -> None:
        self.operator, self.source, self.reaction_s = operator, source, reaction_s
        self._next_choice = self._next_look = 0.0

    def step(self, t: float, view: Callable[[float], MissionView]) -> None:
        """The operator's turn at ``t``; ``view(t)`` is what it sees (made only when looked)."""
        busy = t < self._next_choice or self.source.busy_until > t
        if busy and t >= self._next_look:  # it watches for an answer while performing
            self.operator.watch(view(t))
            self._next_look = t + LOOK_S
        if busy:
            return
        performance = self.operator.next_gesture(view(t))
        self._next_look = t + LOOK_S
        if performance is None:
            self._next_choice = t + IDLE_LOOK_S
            return
        segment = self.source.perform(performance.gesture, at=t, emphasis=performance.emphasis)
        self._next_choice = segment.end + self.reaction_s


class ScriptedOperator:
    """Performs the scenario's script: each gesture at its time (or when free after it).

    A step the vehicle did not answer is repeated, emphasised, while there is room for one
    more performance (about ``gesture_s``) before the next step is due: the script is the
    plan, and a repeat never delays it. After the last step, repeats are bounded by the
    operator's ``max_repeats``."""

    def __init__(self, scenario: Scenario, gesture_s: float = 4.0, seed: int | None = None) -> None:
        self._steps = list(scenario.operator.script)
        self.gesture_s = gesture_s
        self.persistence = persistence_for(
            scenario.vehicle, scenario.seed if seed is None else seed
        )

    def watch(self, view: MissionView) -> None:
        """A look at the vehicle while performing."""
        self.persistence.see(view)

    def next_gesture(self, view: MissionView) -> Performance | None:
        self.persistence.look(view)
        if self._steps and self._steps[0].at <= view.time:
            return self.persistence.start(self._steps.pop(0).gesture, view)
        due = self._steps[0].at if self._steps else math.inf
        return self.persistence.repeat(view) if view.time + self.gesture_s <= due else None


class ReactiveOperator:
    """Chooses the next gesture from what it sees.

    It expects each motion gesture to move the vehicle for about ``latency_s`` plus the
    gesture's own length, so it stops early and accepts getting close rather than exact.
    What it plans goes through ``correction`` (the vehicle doing something unasked) and then
    ``persistence`` (repeat what went unanswered, emphasised)."""

    def __init__(self, scenario: Scenario, gesture_s: float = 4.0, seed: int | None = None) -> None:
        self.scenario = scenario
        self.quad = scenario.vehicle == Vehicle.QUADROTOR
        self.settings = scenario.commander
        self.gesture_s = gesture_s
        self._emergency = [Gesture.from_label(g) for g in scenario.mission.emergency]
        vocabulary = scenario.commander.vocabulary
        # what the commander obeys: a person keeps to the gestures they were told
        self._table = {
            g: c
            for g, c in COMMAND_TABLE[scenario.vehicle].items()
            if not vocabulary or g.label in vocabulary
        }
        self.persistence = persistence_for(
            scenario.vehicle, scenario.seed if seed is None else seed
        )
        self._expected_scale = 1.0  # the speed scale the operator has asked for
        self._longest_gesture_s = gesture_s  # the rover's: of its own gestures seen so far
        self._last_choice: tuple[float, Gesture | None] = (-math.inf, None)
        world = scenario.world
        self._obstacles = [(c.xy[0], c.xy[1], c.radius) for c in world.cylinders] + [
            (b.center[0], b.center[1], math.hypot(b.half_size[0], b.half_size[1]))
            for b in world.boxes
        ]  # boxes by their bounding circle

    def watch(self, view: MissionView) -> None:
        """A look at the vehicle while performing."""
        self.persistence.see(view)
        self._note_speed_scale(view)

    def next_gesture(self, view: MissionView) -> Performance | None:
        self.watch(view)
        self._settle_emergency(view)
        planned = self.plan(view)
        wanted = self.correction(view, planned) or planned
        if wanted is not None and wanted not in self._table:
            wanted = None  # outside the mission's vocabulary: never asked for
        return self.persistence.ask(wanted, view)

    def correction(self, view: MissionView, planned: Gesture | None) -> Gesture | None:
        """What to do about what the vehicle does unasked, if anything.

        A motion the operator did not ask for in its last two gestures is stopped (Stop),
        unless the planned gesture replaces or stops it anyway (``plan`` itself stops a
        rover driving off its heading and anything moving near its goal); a speed
        scale dropped unasked is cancelled (Negative), once: whatever the cancel leaves is
        accepted. (A brake latch, asked for or not, is released by ``plan``.)"""
        if self._unasked_motion(view) and self._table.get(planned) not in _REPLACING:
            return Gesture.STOP
        if view.speed_scale < self._expected_scale:
            self._expected_scale = view.speed_scale
            return Gesture.NEGATIVE
        return None

    def _settle_emergency(self, view: MissionView) -> None:
        """On to the next emergency signal once this one is obeyed, or given up on."""
        if (
            self._emergency
            and self.persistence.last is self._emergency[0]
            and (self.persistence.unanswered is None or self.persistence.given_up(view))
        ):
            self._emergency.pop(0)

    def _unasked_motion(self, view: MissionView) -> bool:
        moving = _MOVING.get(view.moving_command)
        asked = {self._table.get(g) for g in self.persistence.recent}
        return moving is not None and moving not in asked

    def _note_speed_scale(self, view: MissionView) -> None:
        """A drop the operator asked for (a recent Slow Down) is expected; so is any rise."""
        if Gesture.SLOW_DOWN in self.persistence.recent or view.speed_scale > self._expected_scale:
            self._expected_scale = view.speed_scale

    def plan(self, view: MissionView) -> Gesture | None:
        """The gesture that takes the mission on from what the operator sees."""
        if not view.armed:
            return None if view.finished else Gesture.ENGINE_START_LEFT
        if self.quad and mode_in(view.mode, FlightMode.TAKING_OFF, FlightMode.LANDING):
            return None
        if view.moving_command == "brake_latched":
            return Gesture.RELEASE_BRAKE
        if view.finished:
            if view.moving_command != "hold":
                return Gesture.STOP
            return Gesture.CUT_ENGINE_LEFT if view.speed < 0.1 else None
        if self._emergency and (
            view.moving_command == "forward" or self.persistence.unanswered is self._emergency[0]
        ):
            return self._emergency[0]  # signalled while moving, insisted on until obeyed
        return self._steer_quadrotor(view) if self.quad else self._steer_rover(view)

    def _steer_quadrotor(self, view: MissionView) -> Gesture | None:
        """Pick the gesture whose motion best closes the gap to the target."""
        assert view.target is not None
        x, y, z = view.position
        error = (view.target[0] - x, view.target[1] - y, view.target[2] - z)
        c, s = math.cos(view.yaw), math.sin(view.yaw)
        forward = (c, s, 0.0)
        left = (-s, c, 0.0)
        ox, oy = self.scenario.operator.position
        toward = (ox - x, oy - y, 0.0)
        norm = math.hypot(toward[0], toward[1]) or 1.0
        toward = (toward[0] / norm, toward[1] / norm, 0.0)
        options = [
            (Gesture.STRAIGHT, forward),
            (Gesture.LEFT, left),
            (Gesture.RIGHT, (-left[0], -left[1], 0.0)),
            (Gesture.UP, (0.0, 0.0, 1.0)),
            (Gesture.DOWN, (0.0, 0.0, -1.0)),
            (Gesture.COME_CLOSE, toward),
        ]
        if view.photo_pending and math.dist(view.position, view.target) < view.target_radius:
            return Gesture.TAKE_PHOTO if view.moving_command == "hold" else Gesture.STOP
        gesture, direction = max(options, key=lambda o: _dot(error, o[1]))
        along = _dot(error, direction)
        reach = self.settings.cruise_speed * view.speed_scale * self.gesture_s * 0.5
        if (
            view.precise
            and view.moving_command == "hold"
            and along < 2 * reach
            and (view.speed_scale > self.settings.speed_floor)
        ):
            return Gesture.SLOW_DOWN  # creep onto it
        if along < max(0.5 * view.target_radius, 0.3):
            return Gesture.STOP if view.moving_command != "hold" else None
        if view.moving_command != "hold" and along < reach:
            return Gesture.STOP  # close: let it settle, then correct
        return gesture

    def _steer_rover(self, view: MissionView) -> Gesture | None:
        self._time_own_gesture(view.time)
        gesture = self._rover_gesture(view)
        self._last_choice = (view.time, gesture)
        return gesture

    def _rover_gesture(self, view: MissionView) -> Gesture | None:
        assert view.target is not None
        x, y, _ = view.position
        distance = math.hypot(view.target[0] - x, view.target[1] - y)
        ox, oy = self.scenario.operator.position
        near_operator = math.hypot(view.target[0] - ox, view.target[1] - oy) < (
            self.settings.follow_offset + view.target_radius
        )
        if near_operator and distance > view.target_radius:
            return Gesture.FOLLOW  # call it back to the operator
        if view.moving_command == "hold" and abs(view.yaw_rate) > ROVER_SETTLED_YAW_RATE:
            return None  # still turning: judge the heading once it has settled
        forward = view.moving_command == "forward"
        if forward and self._blocked((x, y), view.yaw, self._stopping_distance(view.speed)):
            return Gesture.STOP  # about to hit something: stop first, steer round it after
        aim = self._around_obstacles((x, y), view.target[:2])
        error = wrap_angle(math.atan2(aim[1] - y, aim[0] - x) - view.yaw)
        per_gesture = self.settings.turn_rate * self._longest_gesture_s
        if view.photo_pending and abs(error) < 0.15:
            return Gesture.TAKE_PHOTO if view.moving_command == "hold" else Gesture.STOP
        coarse = max(0.5 * per_gesture, ROVER_FINE_HEADING)  # what one turn gesture can fix
        if abs(error) > coarse and (distance > view.target_radius or view.photo_pending):
            if forward:
                return Gesture.STOP
            return Gesture.LEFT if error > 0 else Gesture.RIGHT
        if distance > view.target_radius and not view.photo_pending:
            return self._drive_on(view, error)
        return Gesture.STOP if view.moving_command != "hold" else None

    def _drive_on(self, view: MissionView, error: float) -> Gesture:
        """Straight, unless what one more Straight would carry the rover into lies ahead:
        then stop, creep or turn away from it."""
        position, speed = view.position[:2], self.settings.cruise_speed * view.speed_scale
        travel = speed * self._longest_gesture_s + self._stopping_distance(speed)
        obstacle = self._blocked(position, view.yaw, travel)
        if obstacle is None:
            if self._fenced_off(view, travel) and abs(error) > ROVER_FINE_HEADING:
                # the fence would stop it short of the target: turn first
                if view.moving_command == "forward":
                    return Gesture.STOP
                return Gesture.LEFT if error > 0 else Gesture.RIGHT
            return Gesture.STRAIGHT
        if view.moving_command == "forward":
            return Gesture.STOP
        if view.speed_scale > self.settings.speed_floor:
            return Gesture.SLOW_DOWN  # an obstacle within one gesture's travel: creep
        across = (obstacle[1] - position[1]) * math.cos(view.yaw) - (
            obstacle[0] - position[0]
        ) * math.sin(view.yaw)
        side = across or -error  # away from it; dead ahead, toward the way round it
        return Gesture.RIGHT if side > 0 else Gesture.LEFT

    def _fenced_off(self, view: MissionView, ahead: float) -> bool:
        """Whether, heading as it does, the rover meets the fence's margin (where the
        commander stops it) less than ``ahead`` in front and before it is level with the
        target."""
        fence = self.scenario.world.geofence
        if fence is None or view.target is None:
            return False
        margin = self.settings.geofence_margin
        heading = (math.cos(view.yaw), math.sin(view.yaw))
        to_target = sum((view.target[i] - view.position[i]) * heading[i] for i in range(2))
        for axis in range(2):
            u = heading[axis]
            if abs(u) < 1e-9:
                continue
            edge = fence.upper[axis] - margin if u > 0 else fence.lower[axis] + margin
            reach = (edge - view.position[axis]) / u
            if reach < min(ahead, to_target):
                return True
        return False

    def _stopping_distance(self, speed: float) -> float:
        """How far the rover goes at ``speed`` if a Stop starts now: the Stop's latency, then
        the commander's braking."""
        return speed * ROVER_STOP_LATENCY_S + speed * speed / (2 * self.settings.accel_limit)

    def _time_own_gesture(self, now: float) -> None:
        """Learn how long this operator's own gestures take (a person knows their pace): the
        time since the last choice, less the reaction time; the longest one counts (but not
        two gestures in a row, when another rule chose one in between)."""
        chosen_at, performed = self._last_choice
        took = now - chosen_at - self.scenario.operator.reaction_time_s
        if performed is not None and took < 2 * self._longest_gesture_s:
            self._longest_gesture_s = max(self._longest_gesture_s, took)

    def _blocked(
        self, position: tuple[float, float], heading: float, ahead: float
    ) -> tuple[float, float, float] | None:
        """The nearest obstacle on the path less than ``ahead`` in front, if any."""
        ux, uy = math.cos(heading), math.sin(heading)
        nearest, first = math.inf, None
        for obstacle in self._obstacles:
            cx, cy, radius = obstacle
            along = (cx - position[0]) * ux + (cy - position[1]) * uy
            across = (cy - position[1]) * ux - (cx - position[0]) * uy
            if 0.0 < along < min(nearest, ahead + radius) and abs(across) < (
                radius + ROVER_HALF_WIDTH + 0.1
            ):
                nearest, first = along, obstacle
        return first

    def _around_obstacles(
        self, start: tuple[float, float], goal: tuple[float, float]
    ) -> tuple[float, float]:
        """Where to head: the goal, or a point beside the first obstacle that the straight
        line to it would clip, on the side the line already passes."""
        dx, dy = goal[0] - start[0], goal[1] - start[1]
        length = math.hypot(dx, dy)
        if length < 1e-6:
            return goal
        ux, uy = dx / length, dy / length
        first = None
        for cx, cy, radius in self._obstacles:
            along = (cx - start[0]) * ux + (cy - start[1]) * uy
            across = (cy - start[1]) * ux - (cx - start[0]) * uy  # > 0: obstacle on the left
            clearance = radius + ROVER_CLEARANCE
            if (
                0.0 < along < length
                and abs(across) < clearance
                and (first is None or along < first[0])
            ):
                first = (along, cx, cy, across, clearance)
        if first is None:
            return goal
        _, cx, cy, across, clearance = first
        side = -1.0 if across >= 0 else 1.0  # pass it on the far side from its centre
        return (cx - side * clearance * uy, cy + side * clearance * ux)


_MOVING = {c.value: c for c in MOTIONS | HAZARDS}  # the commander's displayed motion
_REPLACING = MOTIONS | HAZARDS | {Command.STOP, Command.BRAKE, Command.CANCEL, Command.CUT}


def _dot(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    return sum(p * q for p, q in zip(a, b, strict=True))
