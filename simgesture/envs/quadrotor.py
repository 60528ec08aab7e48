"""The quadrotor env: velocity commands to a MuJoCo X-frame quadrotor."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import mujoco
import numpy as np

from simgesture.envs import constants as names
from simgesture.envs.base import ContactReadout, VehicleEnv, observation_box
from simgesture.envs.controllers import QuadrotorParams, QuadrotorVelocityController
from simgesture.envs.modes import FlightMode
from simgesture.envs.scene import VehicleSpec
from simgesture.envs.world import StartPose
from simgesture.rotation import yaw_of

DEFAULT_HOVER_HEIGHT = 1.5  # m
TAKEOFF_SPEED = 0.8  # m/s
LANDING_SPEED = 0.5  # m/s
TOUCHDOWN_SECONDS = 0.2  # ground contact at low speed for this long ends a landing
GROUNDED_SECONDS = 0.5  # ground contact in flight for this long means landed


class QuadrotorEnv(VehicleEnv):
    """A 1.3 kg X-frame quadrotor flown by world-frame velocity and yaw-rate commands.

    **Action** ``Box(4,)`` float64, physical units: ``vx, vy, vz`` in [-1, 1] m/s (world
    frame) and yaw rate in [-1, 1] rad/s — speeds for flying near a person by gesture, and at
    the same time Gymnasium's recommended symmetric, normalised box. Out-of-range values are
    clipped and ``info["action_clipped"]`` is set; NaN or infinite values raise ``ValueError``.
    A zero command holds position and heading. Actions act only in ``FlightMode.FLYING``.

    **Observation** ``Box(17,)`` float64: position (3, m, world), orientation quaternion
    (4, w x y z, body→world), linear velocity (3, m/s, world), angular velocity (3, rad/s,
    body), accelerometer specific force (3, m/s², body; reads +g up at rest; saturates at
    ±16 g like a consumer IMU), flight mode (1). Bounds are finite: a state beyond them counts
    as diverged.

    **Flight modes** (``FlightMode``): the vehicle starts ``DISARMED`` on the ground unless
    ``reset(options={"start_mode": "hover"})`` starts it ``FLYING`` at the start pose (default
    height 1.5 m). ``arm()``, ``takeoff(height)``, ``land()`` and ``disarm()`` change mode and
    return whether they were accepted; a refused request says why in the next ``info["refusal"]``.
    ``disarm()`` is refused while airborne.

    **Info**: ``time``, ``mode``, ``armed``, ``airborne``, ``ground_contact``, ``collided``,
    ``collisions`` (names hit this step), ``geofence_breach``, ``action_clipped``,
    ``action_ignored``, ``command`` (the applied command), ``diverged``, ``crashed``,
    ``refusal``.

    **Episode end**: terminated when the physics diverges (``info["diverged"]`` says why) or the
    vehicle has flipped onto something (``info["crashed"]``), after which ``step`` raises
    ``gymnasium.error.ResetNeeded`` until ``reset``; truncated by the registered time limit
    (10 minutes). The reward is 0: missions score runs with their own terms.

    **Arguments**: ``render_mode`` (None or "rgb_array", the chase camera), ``width``,
    ``height`` (camera images), ``world`` (a ``World``), ``reset_noise_scale`` (uniform start
    jitter in m and rad).
    """

    vehicle: ClassVar[VehicleSpec] = VehicleSpec(
        names.QUADROTOR, names.QUADROTOR_XML, timestep=1.0 / 200.0
    )
    action_high: ClassVar[np.ndarray] = np.array([1.0, 1.0, 1.0, 1.0])
    ground_clearance: ClassVar[float] = 0.0875  # skids 0.5 mm into the floor: in contact

    def __init__(
        self,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        world=None,
        reset_noise_scale: float = 0.01,
        params: QuadrotorParams | None = None,
    ) -> None:
        super().__init__(render_mode, width, height, world, reset_noise_scale)
        self.params = params or QuadrotorParams()
        self.controller = QuadrotorVelocityController(self.params, self.control_dt)
        self.observation_space = observation_box(
            accelerometer=True, extra_low=[0.0], extra_high=[len(FlightMode) - 1]
        )
        self.mode = FlightMode.DISARMED
        self.takeoff_height = DEFAULT_HOVER_HEIGHT

    # -- flight-mode interface --------------------------------------------------------------

    def arm(self) -> bool:
        """Start the rotors at idle; only from ``DISARMED`` on the ground."""
        if self.mode is not FlightMode.DISARMED:
            return self._refuse(f"arm refused: already armed ({self.mode.name})")
        if self.airborne:
            return self._refuse("arm refused: not on the ground")
        self.mode = FlightMode.LANDED
        return True

    def takeoff(self, height: float = DEFAULT_HOVER_HEIGHT) -> bool:
        """Climb to ``height`` (m above the floor) and hover; only when armed on the ground."""
        if not (math.isfinite(height) and 0.3 <= height <= 20.0):
            raise ValueError(f"takeoff height must be within [0.3, 20] m, got {height!r}")
        if self.mode is not FlightMode.LANDED:
            return self._refuse(
                f"takeoff refused: vehicle is {self.mode.name}, not armed on the ground"
            )
        self.takeoff_height = float(height)
        self._start_controller()
        self.mode = FlightMode.TAKING_OFF
        return True

    def land(self) -> bool:
        """Descend where the vehicle is until touchdown, then idle (still armed)."""
        if self.mode not in (FlightMode.FLYING, FlightMode.TAKING_OFF):
            return self._refuse(f"land refused: vehicle is {self.mode.name}")
        self.mode = FlightMode.LANDING
        return True

    def disarm(self) -> bool:
        """Stop the rotors; refused unless the vehicle is on the ground."""
        if self.mode in (FlightMode.TAKING_OFF, FlightMode.FLYING, FlightMode.LANDING):
            qpos, _ = self._pose_state()
            return self._refuse(f"disarm refused: {self.mode.name} at {qpos[2]:.2f} m; land first")
        self.mode = FlightMode.DISARMED
        return True

    @property
    def armed(self) -> bool:
        return self.mode is not FlightMode.DISARMED

    @property
    def airborne(self) -> bool:
        return not self._ground_contact and self._pose_state()[0][2] > self.ground_clearance + 0.02

    def _refuse(self, reason: str) -> bool:
        self._refusal = reason
        return False

    # -- VehicleEnv hooks -------------------------------------------------------------------

    def _reset_vehicle(self, start: StartPose, options: dict[str, Any]) -> None:
        start_mode = options.pop("start_mode", "disarmed")
        self._ground_steps = 0
        self._ground_contact = False
        self._last_command = (0.0, 0.0, 0.0, 0.0)
        self._ignored = False
        self._crash: str | None = None
        if start_mode == "disarmed":
            self.mode = FlightMode.DISARMED
        elif start_mode == "hover":
            hover = self.scene.id(mujoco.mjtObj.mjOBJ_KEY, names.HOVER_KEY)
            mujoco.mj_resetDataKeyframe(self.model, self.data, hover)
            hover_start = StartPose(
                start.x, start.y, DEFAULT_HOVER_HEIGHT if start.z is None else start.z, start.yaw
            )
            self._place(hover_start)
            self.mode = FlightMode.FLYING
            self._start_controller()
        else:
            raise ValueError(f"start_mode must be 'disarmed' or 'hover', got {start_mode!r}")
        mujoco.mj_forward(self.model, self.data)
        self._ground_contact = self._contacts().ground

    def _start_controller(self) -> None:
        qpos, _ = self._pose_state()
        self.controller.reset((qpos[0], qpos[1], qpos[2]), yaw_of(*qpos[3:7]))

    def _apply(self, command: list[float]) -> None:
        mode = self.mode
        ctrl = self.data.ctrl
        self._ignored = mode is not FlightMode.FLYING and any(command)
        if mode is FlightMode.DISARMED:
            ctrl[:] = 0.0
            self._last_command = (0.0, 0.0, 0.0, 0.0)
            return
        if mode is FlightMode.LANDED:
            ctrl[:] = self.params.idle_thrust
            self._last_command = (0.0, 0.0, 0.0, 0.0)
            return
        if mode is FlightMode.TAKING_OFF:
            gap = self.takeoff_height - self.controller.ref_position[2]
            vz = max(-TAKEOFF_SPEED, min(TAKEOFF_SPEED, 2.0 * gap))
            command = [0.0, 0.0, vz, 0.0]
        elif mode is FlightMode.LANDING:
            command = [0.0, 0.0, -LANDING_SPEED, 0.0]
        qpos, qvel = self._pose_state()
        ctrl[:] = self.controller.thrusts(command, qpos[0:3], qpos[3:7], qvel[0:3], qvel[3:6])
        self._last_command = tuple(command)

    def _after_step(self, contacts: ContactReadout) -> None:
        self._ground_contact = contacts.ground
        qpos, qvel = self._pose_state()
        slow = abs(qvel[2]) < 0.2
        self._ground_steps = self._ground_steps + 1 if contacts.ground and slow else 0
        grounded_for = self._ground_steps * self.control_dt
        if self.mode is FlightMode.TAKING_OFF:
            # Done once the reference has arrived and the vehicle has caught up with it, so
            # that hovering starts without the climb's momentum.
            reference_gap = abs(self.takeoff_height - self.controller.ref_position[2])
            if (
                reference_gap < 0.005
                and abs(self.takeoff_height - qpos[2]) < 0.01
                and abs(qvel[2]) < 0.05
            ):
                self.mode = FlightMode.FLYING
        elif (self.mode is FlightMode.LANDING and grounded_for >= TOUCHDOWN_SECONDS) or (
            self.mode is FlightMode.FLYING and grounded_for >= GROUNDED_SECONDS
        ):
            self.mode = FlightMode.LANDED

    def _crashed(self, contacts: ContactReadout) -> bool:
        touching = contacts.ground or contacts.collisions
        self._crash = "flipped over" if self._uprightness() < 0.0 and touching else None
        return self._crash is not None

    def _observation(self) -> np.ndarray:
        qpos, qvel = self._pose_state()
        return np.array(
            qpos + qvel + self._accelerometer_reading() + [float(self.mode)], dtype=np.float64
        )

    def _info(self, contacts: ContactReadout, clipped: bool) -> dict[str, Any]:
        info = self._common_info(contacts, clipped)
        info.update(
            mode=self.mode.name,
            armed=self.armed,
            airborne=self.airborne,
            action_ignored=self._ignored,
            command=self._last_command,
            crashed=self._crash,
        )
        return info
