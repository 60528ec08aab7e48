"""The rover env: (v, ω) commands to a MuJoCo differential-drive rover."""

from __future__ import annotations

from typing import Any, ClassVar

import mujoco
import numpy as np

from simgesture.envs import constants as names
from simgesture.envs.base import STATE_LIMITS, ContactReadout, VehicleEnv, observation_box
from simgesture.envs.controllers import RoverDriveController, RoverParams
from simgesture.envs.modes import DriveMode
from simgesture.envs.scene import VehicleSpec
from simgesture.envs.world import StartPose

_DRIVE_GROUP = 1  # actuator group of the wheel motors in assets/rover/rover.xml


class RoverEnv(VehicleEnv):
    """A 6 kg differential-drive rover driven by forward speed and turn rate.

    **Action** ``Box(2,)`` float64, physical units: ``v`` in [-1, 1] m/s (forward),
    ``ω`` in [-1, 1] rad/s (counter-clockwise seen from above); like the quadrotor's, a
    physical-unit box that is also Gymnasium's recommended normalised one. The controller limits
    acceleration (1.5 m/s², 5 rad/s²) and wheel speed. Out-of-range values are clipped and
    ``info["action_clipped"]`` is set; NaN or infinite values raise ``ValueError``.

    **Observation** ``Box(16,)`` float64: position (3, m, world), orientation quaternion
    (4, w x y z), linear velocity (3, m/s, world), angular velocity (3, rad/s, body), wheel
    speeds (2, rad/s, left and right), drive mode (1).

    **Drive modes** (``DriveMode``): the rover starts ``DISABLED`` unless
    ``reset(options={"start_mode": "enabled"})``. ``enable_motors()``, ``disable_motors()``
    and ``set_brake(engaged)`` change mode and return whether they were accepted.

    **Info**: ``time``, ``mode``, ``armed`` (motors enabled), ``airborne`` (no wheel on the
    ground), ``ground_contact``, ``collided``, ``collisions``, ``geofence_breach``,
    ``action_clipped``, ``action_ignored``, ``command``, ``diverged``, ``crashed``, ``refusal``.

    **Episode end**: terminated when the physics diverges or the rover tips over (stepping on
    raises ``gymnasium.error.ResetNeeded`` until ``reset``); truncated by the registered time
    limit (10 minutes). The reward is 0: missions score runs themselves.

    **Arguments**: as ``QuadrotorEnv``, with ``params`` a ``RoverParams``.
    """

    vehicle: ClassVar[VehicleSpec] = VehicleSpec(names.ROVER, names.ROVER_XML, timestep=1.0 / 200.0)
    action_high: ClassVar[np.ndarray] = np.array([1.0, 1.0])
    ground_clearance: ClassVar[float] = 0.0795  # wheels 0.5 mm into the floor: in contact

    def __init__(
        self,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        world=None,
        reset_noise_scale: float = 0.01,
        params: RoverParams | None = None,
    ) -> None:
        super().__init__(render_mode, width, height, world, reset_noise_scale)
        self.params = params or RoverParams()
        self.controller = RoverDriveController(self.params, self.control_dt)
        speed = [-STATE_LIMITS.angular_speed] * 2, [STATE_LIMITS.angular_speed] * 2
        self.observation_space = observation_box(
            accelerometer=False,
            extra_low=[*speed[0], 0.0],
            extra_high=[*speed[1], len(DriveMode) - 1],
        )
        self.mode = DriveMode.DISABLED

    def _load_world(self, world) -> None:
        super()._load_world(world)
        joints = [self.scene.id(mujoco.mjtObj.mjOBJ_JOINT, j) for j in names.ROVER_WHEEL_JOINTS]
        self._wheel_dofs = [int(self.model.jnt_dofadr[j]) for j in joints]

    # -- drive-mode interface ---------------------------------------------------------------

    def enable_motors(self) -> bool:
        """Power the wheel motors (no motion by itself)."""
        if self.mode is DriveMode.BRAKED:
            self._refusal = "enable refused: brake engaged; release it first"
            return False
        self._set_mode(DriveMode.ENABLED)
        return True

    def disable_motors(self) -> bool:
        """Cut power to both wheel motors: the rover rolls freely."""
        self._set_mode(DriveMode.DISABLED)
        return True

    def set_brake(self, engaged: bool) -> bool:
        """Lock the wheels (motors hold zero speed) or release them back to ``ENABLED``."""
        if engaged:
            self._set_mode(DriveMode.BRAKED)
        elif self.mode is DriveMode.BRAKED:
            self._set_mode(DriveMode.ENABLED)
        return True

    def _set_mode(self, mode: DriveMode) -> None:
        self.mode = mode
        self.model.opt.disableactuator = (1 << _DRIVE_GROUP) if mode is DriveMode.DISABLED else 0
        if mode is not DriveMode.ENABLED:
            self.controller.reset()

    # -- VehicleEnv hooks -------------------------------------------------------------------

    def _reset_vehicle(self, start: StartPose, options: dict[str, Any]) -> None:
        start_mode = options.pop("start_mode", "disabled")
        if start_mode not in ("disabled", "enabled"):
            raise ValueError(f"start_mode must be 'disabled' or 'enabled', got {start_mode!r}")
        self._set_mode(DriveMode.ENABLED if start_mode == "enabled" else DriveMode.DISABLED)
        self.controller.reset()
        self._last_command = (0.0, 0.0)
        self._ignored = False
        self._crash: str | None = None

    def _apply(self, command: list[float]) -> None:
        ctrl = self.data.ctrl
        if self.mode is DriveMode.ENABLED:
            ctrl[:] = self.controller.wheel_speeds(command[0], command[1])
            self._last_command = (command[0], command[1])
            self._ignored = False
        else:
            ctrl[:] = 0.0
            self._last_command = (0.0, 0.0)
            self._ignored = any(command)

    def _crashed(self, contacts: ContactReadout) -> bool:
        self._crash = "tipped over" if self._uprightness() < 0.3 else None
        return self._crash is not None

    def _observation(self) -> np.ndarray:
        qpos, qvel = self._pose_state()
        wheels = [float(self.data.qvel[d]) for d in self._wheel_dofs]
        return np.array(qpos + qvel + wheels + [float(self.mode)], dtype=np.float64)

    def _info(self, contacts: ContactReadout, clipped: bool) -> dict[str, Any]:
        info = self._common_info(contacts, clipped)
        info.update(
            mode=self.mode.name,
            armed=self.mode is not DriveMode.DISABLED,
            airborne=not contacts.ground,
            action_ignored=self._ignored,
            command=self._last_command,
            crashed=self._crash,
        )
        return info
