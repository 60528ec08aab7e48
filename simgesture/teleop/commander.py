"""The command state machine, one per vehicle, implementing the command table.

It is pure: ``on_gesture`` takes a decided gesture and returns the log events and the vehicle
requests (arm, take off, land, disarm, brake, photo...) for the episode loop to carry out;
``setpoint`` turns the current motion into a rate-limited, geofence-clamped velocity action
(the speed toward each fence face is kept low enough for braking to stop inside it).
Safety rules: never disarm in the air (land first, disarm on touchdown); a brake latch holds
against every motion command until Release Brake; a watchdog holds the vehicle when verdicts
stop arriving; when sensing is lost (too little is live to decide from) it stops acting on
gestures and holds, the quadrotor landing after ``land_after_s`` without sensing, and resumes
when sensing returns; gestures that mean nothing to the vehicle are rejected.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from simgesture.envs.modes import DriveMode, FlightMode, VehicleMode, mode_in
from simgesture.envs.world import Geofence
from simgesture.rotation import wrap_angle
from simgesture.vocabulary import COMMAND_TABLE, MOTIONS, Command, Gesture, Vehicle


class Policy(enum.Enum):
    """How long a motion command lasts."""

    MOMENTARY = "momentary"  # while it keeps being recognised; then decays to hold
    LATCHED = "latched"  # until Stop (or Brake, Cancel, a hazard)


class Request(enum.Enum):
    ARM = "arm"
    TAKEOFF = "takeoff"
    LAND = "land"
    DISARM = "disarm"
    ENABLE = "enable"
    DISABLE = "disable"
    BRAKE_ON = "brake_on"
    BRAKE_OFF = "brake_off"
    PHOTO = "photo"
    MARK_HAZARD_LEFT = "mark_hazard_left"
    MARK_HAZARD_RIGHT = "mark_hazard_right"


@dataclass(frozen=True)
class Event:
    """One line of the command log."""

    time: float
    kind: str  # "accepted", "rejected", "ignored" or "safety"
    gesture: str
    command: str
    reason: str


@dataclass(frozen=True)
class VehicleState:
    """What the command layer needs to know about the vehicle."""

    position: tuple[float, float, float]
    yaw: float
    mode: VehicleMode
    airborne: bool
    armed: bool
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m/s, world frame

    @classmethod
    def of(cls, readout) -> VehicleState:
        """The state an env's ``VehicleReadout`` (``env.readout()``) gives."""
        return cls(
            readout.position,
            readout.yaw,
            readout.mode,
            readout.airborne,
            readout.armed,
            readout.velocity,
        )


@dataclass(frozen=True)
class CommanderSettings:
    # momentary: a motion lasts while it is recognised; latched: until Stop (or a hazard)
    policy: Policy = Policy.MOMENTARY
    momentary_timeout_s: float = 1.0  # a motion ends this long after its last recognition
    cruise_speed: float = 0.8  # m/s
    turn_rate: float = 0.3  # rad/s (the rover turns; the quadrotor strafes)
    strafe_speed: float = 0.6  # m/s, the quadrotor's Left/Right
    climb_speed: float = 0.4  # m/s
    takeoff_height: float = 1.5  # m
    min_altitude: float = 0.6  # m: descending stops here (near the ground is dangerous)
    standoff: float = 2.5  # m: closest approach to the operator
    follow_offset: float = 3.0  # m in front of the operator
    speed_floor: float = 0.25  # Slow Down halves the speed scale down to this
    accel_limit: float = 1.0  # m/s^2, set-point rate limit
    yaw_accel_limit: float = 1.5  # rad/s^2
    hazard_seconds: float = 2.0  # how long the move away from a hazard lasts
    watchdog_s: float = 1.0  # hold when no verdict has arrived for this long
    land_after_s: float = 10.0  # the quadrotor lands after this long without sensing
    geofence_margin: float = 0.5  # m: the vehicle stops at least this far inside the fence
    fence_brake_accel: float = 0.5  # m/s^2: braking planned at the fence, below accel_limit
    fence_lag_s: float = 0.45  # s: how long the vehicle's velocity lags its set-point
    # the gestures the commander obeys, by label; () for every gesture of the vehicle. A
    # phone mission keeps to what a phone tells apart (docs/live.md).
    vocabulary: tuple[str, ...] = ()


@dataclass
class _Motion:
    command: Command
    until: float = math.inf  # momentary expiry, or the end of a hazard manoeuvre


@dataclass
class Commander:
    """The state machine for ``vehicle`` (a ``Vehicle`` or its name, "quadrotor" or
    "rover")."""

    vehicle: Vehicle
    settings: CommanderSettings = field(default_factory=CommanderSettings)
    operator_xy: tuple[float, float] = (0.0, 0.0)
    geofence: Geofence | None = None

    def __post_init__(self) -> None:
        try:
            self.vehicle = Vehicle(self.vehicle)
        except ValueError:
            raise ValueError(f"unknown vehicle {self.vehicle!r}") from None
        vocabulary = self.settings.vocabulary
        self.table = COMMAND_TABLE[self.vehicle]
        if vocabulary:
            self.table = {g: c for g, c in self.table.items() if g.label in vocabulary}
        self.brake_latched = False
        self.speed_scale = 1.0
        self.motion: _Motion | None = None
        self.disarm_on_touchdown = False
        self.last_command: Command | None = None
        self._previous_scale = 1.0
        self._setpoint = [0.0] * (4 if self.vehicle is Vehicle.QUADROTOR else 2)
        self.holding_reason: str | None = None
        self.sensing_lost_since: float | None = None  # when sensing was lost; None: it is not

    @property
    def state(self) -> str:
        """A name for the log: what the commander is doing."""
        if self.brake_latched:
            return "brake_latched"
        if self.motion is not None:
            return self.motion.command.value
        return "hold"

    # -- gestures ---------------------------------------------------------------------------

    def on_gesture(
        self, t: float, gesture: Gesture, vehicle: VehicleState, repeat: bool = False
    ) -> tuple[list[Event], list[Request]]:
        """Apply one decided gesture; returns the log events and vehicle requests.

        ``repeat``: the decision repeats the gesture instance going on
        (``recognition.decisions.instances``). A motion is refreshed by it, and Stop, which
        changes nothing twice, is obeyed again; a one-shot command (a photo, Slow Down,
        Engine Start...) is not done twice."""
        if gesture is Gesture.NULL:
            return [], []
        if self.sensing_lost_since is not None:
            return [self._event(t, "rejected", gesture, None, "sensing lost: holding")], []
        command = self.table.get(gesture)
        if command is None:
            outside = gesture in COMMAND_TABLE[self.vehicle]
            reason = (
                f"{gesture.label} is not in this mission's vocabulary"
                if outside
                else f"{gesture.label} is not applicable to the {self.vehicle}"
            )
            return [self._event(t, "rejected", gesture, None, reason)], []
        if repeat and command not in MOTIONS and command is not Command.STOP:
            return [
                self._event(
                    t, "ignored", gesture, command, "the same gesture, still being performed"
                )
            ], []
        events, requests = self._apply(t, gesture, command, vehicle)
        if events and events[0].kind == "accepted" and command is not Command.CANCEL:
            self.last_command = command
        return events, requests

    def _apply(
        self, t: float, gesture: Gesture, command: Command, vehicle: VehicleState
    ) -> tuple[list[Event], list[Request]]:
        accept = [self._event(t, "accepted", gesture, command, "")]
        quad = self.vehicle is Vehicle.QUADROTOR
        if command is Command.START:
            if vehicle.armed:
                return [self._event(t, "ignored", gesture, command, "already started")], []
            return accept, [Request.ARM, Request.TAKEOFF] if quad else [Request.ENABLE]
        if command is Command.CUT:
            if not vehicle.armed:
                return [self._event(t, "ignored", gesture, command, "already stopped")], []
            if self.disarm_on_touchdown:
                return [self._event(t, "ignored", gesture, command, "already landing")], []
            self.motion = None
            if quad and (
                vehicle.airborne or mode_in(vehicle.mode, FlightMode.TAKING_OFF, FlightMode.FLYING)
            ):
                self.disarm_on_touchdown = True
                return [
                    self._event(
                        t,
                        "accepted",
                        gesture,
                        command,
                        "airborne: landing first, disarm on touchdown",
                    )
                ], [Request.LAND]
            return accept, [Request.DISARM] if quad else [Request.DISABLE]
        if command in MOTIONS:
            reason = self._motion_refusal(vehicle)
            if reason:
                return [self._event(t, "rejected", gesture, command, reason)], []
            until = (
                t + self.settings.momentary_timeout_s
                if self.settings.policy is Policy.MOMENTARY
                else math.inf
            )
            self.motion = _Motion(command, until)
            return accept, []
        if command is Command.SLOW_DOWN:
            self._previous_scale = self.speed_scale
            self.speed_scale = max(self.settings.speed_floor, self.speed_scale / 2)
            return [
                self._event(t, "accepted", gesture, command, f"speed scale {self.speed_scale:g}")
            ], []
        if command is Command.STOP:
            self.motion = None
            return accept, []
        if command is Command.BRAKE:
            self.motion, self.brake_latched = None, True
            return accept, [] if quad else [Request.BRAKE_ON]
        if command is Command.RELEASE:
            if not self.brake_latched:
                return [self._event(t, "ignored", gesture, command, "brake not latched")], []
            self.brake_latched = False
            return accept, [] if quad else [Request.BRAKE_OFF]
        if command in (Command.HAZARD_LEFT, Command.HAZARD_RIGHT):
            self.motion = _Motion(command, t + self.settings.hazard_seconds)
            mark = (
                Request.MARK_HAZARD_LEFT
                if command is Command.HAZARD_LEFT
                else Request.MARK_HAZARD_RIGHT
            )
            return accept, [mark]
        if command is Command.CANCEL:
            self.motion = None
            if self.last_command is Command.SLOW_DOWN:
                self.speed_scale = self._previous_scale
            cancelled = self.last_command.value if self.last_command else "nothing"
            return [
                self._event(t, "accepted", gesture, command, f"cancelled {cancelled}; holding")
            ], []
        if command is Command.PHOTO:
            return accept, [Request.PHOTO]
        raise AssertionError(f"unhandled command {command}")

    def _motion_refusal(self, vehicle: VehicleState) -> str:
        if self.brake_latched:
            return "brake latched: release the brake first"
        if self.vehicle is Vehicle.QUADROTOR and vehicle.mode is not FlightMode.FLYING:
            return f"not flying ({vehicle.mode.name})"
        if self.vehicle is Vehicle.ROVER and vehicle.mode is not DriveMode.ENABLED:
            return f"motors not enabled ({vehicle.mode.name})"
        return ""

    def _event(
        self, t: float, kind: str, gesture: Gesture, command: Command | None, reason: str
    ) -> Event:
        return Event(t, kind, gesture.label, command.value if command else "", reason)

    # -- time -------------------------------------------------------------------------------

    def tick(
        self, t: float, vehicle: VehicleState, last_verdict: float, sensing_lost: str | None
    ) -> tuple[list[Event], list[Request]]:
        """Watchdog, sensing, motion expiry and disarm-on-touchdown; call every control step.
        ``last_verdict``: when the recogniser last gave a verdict (a window classified), so a
        recogniser that stalls, or a source that stops delivering, holds the vehicle after
        ``watchdog_s``; ``sensing_lost``: why the recogniser cannot decide, once it could;
        None while it can."""
        events, requests = self._sensing(t, vehicle, sensing_lost)
        s = self.settings
        stalled = None
        if t - last_verdict > s.watchdog_s:
            stalled = f"no verdict for {t - last_verdict:.1f} s"
        if stalled and self.holding_reason is None and self.motion is not None:
            events.append(Event(t, "safety", "", "hold", f"watchdog: {stalled}"))
        if stalled:
            self.motion = None
        self.holding_reason = stalled
        if self.motion is not None and t >= self.motion.until:
            self.motion = None
        if self.disarm_on_touchdown and vehicle.mode is FlightMode.LANDED:
            self.disarm_on_touchdown = False
            requests.append(Request.DISARM)
            events.append(Event(t, "safety", "", "disarm", "touchdown: disarming"))
        return events, requests

    def _sensing(
        self, t: float, vehicle: VehicleState, lost: str | None
    ) -> tuple[list[Event], list[Request]]:
        """Hold when sensing is lost, land after ``land_after_s`` of it, resume when back."""
        since = self.sensing_lost_since
        if lost is None:
            if since is None:
                return [], []
            self.sensing_lost_since = None
            return [Event(t, "safety", "", "resume", f"sensing back after {t - since:.1f} s")], []
        if since is None:
            self.sensing_lost_since, self.motion = t, None
            return [Event(t, "safety", "", "hold", f"sensing lost: {lost}")], []
        self.motion = None
        landing = (
            self.vehicle is Vehicle.QUADROTOR
            and not self.disarm_on_touchdown
            and vehicle.armed
            and mode_in(vehicle.mode, FlightMode.TAKING_OFF, FlightMode.FLYING)
            and t - since >= self.settings.land_after_s
        )
        if not landing:
            return [], []
        self.disarm_on_touchdown = True
        reason = f"no sensing for {self.settings.land_after_s:g} s: landing"
        return [Event(t, "safety", "", "land", reason)], [Request.LAND]

    # -- set-points -------------------------------------------------------------------------

    def setpoint(self, vehicle: VehicleState, dt: float) -> list[float]:
        """The velocity action for this control step (rate-limited, geofence-clamped)."""
        target = self._target(vehicle)
        s = self.settings
        limits = (
            [s.accel_limit] * 3 + [s.yaw_accel_limit]
            if self.vehicle is Vehicle.QUADROTOR
            else [s.accel_limit, s.yaw_accel_limit]
        )
        self._setpoint = [
            current + max(-lim * dt, min(lim * dt, goal - current))
            for current, goal, lim in zip(self._setpoint, target, limits, strict=True)
        ]
        return list(self._setpoint)

    def _target(self, v: VehicleState) -> list[float]:
        s = self.settings
        quad = self.vehicle is Vehicle.QUADROTOR
        speed = s.cruise_speed * self.speed_scale
        m = self.motion.command if self.motion else None
        forward = turn = climb = lateral = 0.0  # body frame: forward, left, up, yaw rate
        x, y, z = v.position
        to_operator = (self.operator_xy[0] - x, self.operator_xy[1] - y)
        distance = math.hypot(*to_operator)
        bearing = math.atan2(to_operator[1], to_operator[0])
        if m is Command.FORWARD:
            forward = speed
        elif m in (Command.TURN_LEFT, Command.TURN_RIGHT):
            side = 1.0 if m is Command.TURN_LEFT else -1.0
            if quad:  # strafe toward that side, keeping the heading (and the camera) fixed
                lateral = side * s.strafe_speed * self.speed_scale
            else:
                turn = side * s.turn_rate
        elif m is Command.CLIMB:
            climb = s.climb_speed
        elif m is Command.DESCEND:
            climb = -s.climb_speed if z > s.min_altitude else 0.0
        elif m in (Command.APPROACH, Command.RETREAT, Command.FOLLOW):
            if m is Command.FOLLOW:
                gap = distance - s.follow_offset
            elif m is Command.APPROACH:
                gap = max(0.0, distance - s.standoff)
            else:
                gap = -speed
            along = max(-speed, min(speed, gap))
            heading_error = wrap_angle(bearing - v.yaw)
            if quad:  # fly along the line to the operator, whatever the heading
                forward = along * math.cos(heading_error)
                lateral = along * math.sin(heading_error)
            else:  # the rover turns toward (or away from) the operator and drives forward
                facing = heading_error if along >= 0 else wrap_angle(heading_error + math.pi)
                turn = max(-s.turn_rate, min(s.turn_rate, 1.5 * facing))
                forward = abs(along) * max(0.0, math.cos(facing))
        elif m in (Command.HAZARD_LEFT, Command.HAZARD_RIGHT):
            away = -1.0 if m is Command.HAZARD_LEFT else 1.0
            if quad:
                lateral = away * 0.5 * speed
            else:
                forward, turn = -0.3 * speed, -away * s.turn_rate
        c, sn = math.cos(v.yaw), math.sin(v.yaw)
        if not quad:  # the rover may turn anywhere but not drive out through the fence
            return [forward * self._fence_scale(v, forward * c, forward * sn), turn]
        vx, vy = forward * c - lateral * sn, forward * sn + lateral * c
        vx, vy, climb = self._clamp_to_fence(v, vx, vy, climb)
        return [vx, vy, climb, turn]

    def _max_speed_toward(self, v: VehicleState, axis: int, sign: float) -> float:
        """The fastest speed toward one fence face (``axis``, ``sign`` +1 for the upper face)
        from which braking at ``fence_brake_accel`` still stops ``geofence_margin`` inside it,
        after the vehicle has coasted at its actual velocity for the controller's lag."""
        assert self.geofence is not None
        s = self.settings
        face = self.geofence.upper[axis] if sign > 0 else self.geofence.lower[axis]
        distance = sign * (face - v.position[axis])
        coasting = s.fence_lag_s * max(0.0, sign * v.velocity[axis])
        room = distance - s.geofence_margin - coasting
        return math.sqrt(2.0 * s.fence_brake_accel * room) if room > 0.0 else 0.0

    def _clamp_to_fence(
        self, v: VehicleState, vx: float, vy: float, vz: float
    ) -> tuple[float, float, float]:
        """Each velocity component toward a fence face, limited so that braking fits."""
        if self.geofence is None:
            return vx, vy, vz
        out = [vx, vy, vz]
        for axis in range(3):
            if out[axis] > 0.0:
                out[axis] = min(out[axis], self._max_speed_toward(v, axis, 1.0))
            elif out[axis] < 0.0:
                out[axis] = max(out[axis], -self._max_speed_toward(v, axis, -1.0))
        return out[0], out[1], out[2]

    def _fence_scale(self, v: VehicleState, vx: float, vy: float) -> float:
        """The factor in [0, 1] on a horizontal velocity (the rover's forward speed) that
        keeps its component toward each fence face within braking room."""
        if self.geofence is None:
            return 1.0
        scale = 1.0
        for axis, toward in ((0, vx), (1, vy)):
            if toward != 0.0:
                sign = 1.0 if toward > 0.0 else -1.0
                scale = min(scale, self._max_speed_toward(v, axis, sign) / abs(toward))
        return scale
