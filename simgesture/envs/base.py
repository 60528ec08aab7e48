"""What the quadrotor and rover envs share: the scene, stepping, readouts, rendering.

A vehicle env subclasses ``VehicleEnv`` and supplies its spec, its action limits, how an action
becomes actuator controls, and its observation. Physics readouts ("what is the state") live
here; what a mission wants from them is the mission's business.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np

from simgesture.envs import constants as names
from simgesture.envs import scene as scene_lib
from simgesture.envs.modes import VehicleMode
from simgesture.envs.registration import CONTROL_RATE_HZ
from simgesture.envs.world import StartPose, World
from simgesture.rotation import yaw_of, yaw_to_quat


@dataclass(frozen=True)
class StateLimits:
    """Bounds of every observation; a state beyond them has left the physics' valid range
    (the episode ends as diverged), so observations always lie in the observation space."""

    position: float = 1.0e4  # m from the origin, per axis
    speed: float = 200.0  # m/s, per axis
    angular_speed: float = 200.0  # rad/s, per axis and per joint
    accelerometer: float = 16.0 * 9.81  # m/s^2: saturates like a ±16 g consumer IMU


STATE_LIMITS = StateLimits()
# Geom groups a line of sight hits (``sees``): scene geoms and the vehicles' collision geoms,
# not visual-only geoms nor the geofence, which is a rule, not a wall.
_SIGHT_GROUPS = (0, 1, scene_lib.COLLISION_GROUP)
_SIGHT_MASK = np.array([g in _SIGHT_GROUPS for g in range(mujoco.mjNGROUP)], dtype=np.uint8)
SIGHT_RANGE = 12.0  # m: how far ``sees`` looks by default
# MuJoCo resets the state itself when it meets these; the env must still end the episode.
_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)


def observation_box(
    accelerometer: bool, extra_low: list[float], extra_high: list[float]
) -> gymnasium.spaces.Box:
    """The observation space: position, quaternion, linear and angular velocity, optionally the
    accelerometer, then the vehicle's own entries."""
    lim = STATE_LIMITS
    high = (
        [lim.position] * 3
        + [1.0] * 4
        + [lim.speed] * 3
        + [lim.angular_speed] * 3
        + ([lim.accelerometer] * 3 if accelerometer else [])
    )
    low = [-h for h in high] + list(extra_low)
    return gymnasium.spaces.Box(np.array(low), np.array(high + list(extra_high)), dtype=np.float64)


@dataclass(frozen=True)
class ContactReadout:
    """What the vehicle touches this step."""

    ground: bool
    collisions: tuple[str, ...]  # names of obstacles and walls in contact


@dataclass(frozen=True)
class VehicleReadout:
    """The vehicle as of the last ``step`` or ``reset``, by name: the observation's common
    entries and the info's status flags (the same numbers)."""

    position: tuple[float, float, float]  # m, world
    quaternion: tuple[float, float, float, float]  # w x y z, body→world
    velocity: tuple[float, float, float]  # m/s, world
    angular_velocity: tuple[float, float, float]  # rad/s, body
    mode: VehicleMode  # FlightMode or DriveMode
    armed: bool
    airborne: bool
    collided: bool
    geofence_breach: bool

    @property
    def yaw(self) -> float:
        """Heading (rad about world z)."""
        return yaw_of(*self.quaternion)

    @property
    def ground_speed(self) -> float:
        """Horizontal speed (m/s)."""
        return math.hypot(self.velocity[0], self.velocity[1])

    @property
    def yaw_rate(self) -> float:
        """Body angular velocity about z (rad/s)."""
        return self.angular_velocity[2]


class VehicleEnv(gymnasium.Env):
    """Base of the simgesture vehicle envs (see the subclasses for the spec)."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": CONTROL_RATE_HZ,
    }
    vehicle: ClassVar[scene_lib.VehicleSpec]
    action_high: ClassVar[np.ndarray]  # the action box is symmetric: low = -high

    def __init__(
        self,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        world: World | None = None,
        reset_noise_scale: float = 0.01,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self.reset_noise_scale = float(reset_noise_scale)
        self.control_dt = 1.0 / CONTROL_RATE_HZ
        self.action_space = gymnasium.spaces.Box(
            -self.action_high, self.action_high, dtype=np.float64
        )
        self._high = self.action_high.tolist()
        self._renderer: mujoco.Renderer | None = None
        self._terminated = False
        self._load_world(world or World())
        self._new_data()

    # -- scene ------------------------------------------------------------------------------

    def _load_world(self, world: World) -> None:
        self.world = world
        self.scene = scene_lib.compose_scene(self.vehicle, world)
        # Each env owns its model copy: some envs change actuator settings at run time.
        self.model = copy.deepcopy(self.scene.model)
        self.substeps = round(self.control_dt / self.model.opt.timestep)
        if not math.isclose(self.substeps * self.model.opt.timestep, self.control_dt):
            raise ValueError(f"{self.vehicle.name}: timestep must divide the control period")
        self._qpos = self.scene.root_joint_qposadr
        self._dof = self.scene.root_joint_dofadr
        self._geom_category = self.scene.geom_category
        self._touch = self.scene.touch_sensors
        self._onboard_camera = self.scene.id(mujoco.mjtObj.mjOBJ_CAMERA, names.ONBOARD_CAMERA)
        self._base_body = self.model.body(f"{self.scene.vehicle}/{names.BASE_BODY}").id
        self._chase_camera = self.scene.id(mujoco.mjtObj.mjOBJ_CAMERA, names.CHASE_CAMERA)
        self._accelerometer = self._sensor_slice(names.ACCELEROMETER)
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _sensor_slice(self, name: str) -> slice:
        sensor = self.scene.id(mujoco.mjtObj.mjOBJ_SENSOR, name)
        start = int(self.model.sensor_adr[sensor])
        return slice(start, start + int(self.model.sensor_dim[sensor]))

    # -- gymnasium API ----------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset; ``options`` may carry ``world`` (World or mapping), ``start`` (StartPose or
        mapping, inside the arena) and vehicle-specific keys (see the subclass)."""
        super().reset(seed=seed)
        options = dict(options or {})
        world = options.pop("world", None)
        if world is not None:
            world = world if isinstance(world, World) else World.from_dict(world)
            if world != self.world:
                self._load_world(world)
                self._new_data()
        start = options.pop("start", StartPose())
        start = start if isinstance(start, StartPose) else StartPose.from_dict(start)
        self.world.check_in_arena((start.x, start.y), "start")
        mujoco.mj_resetData(self.model, self.data)
        self._place(start)
        self._reset_vehicle(start, options)
        if options:
            raise ValueError(f"unknown reset options: {sorted(options)}")
        mujoco.mj_forward(self.model, self.data)
        self._read_state()
        self._diverged: str | None = None
        self._refusal: str | None = None
        self._terminated = False
        contacts = self._contacts()
        info = self._info(contacts, clipped=False)
        self._readout = self._make_readout(info)
        return self._observation(), info

    def step(self, action):
        if self._terminated:
            raise gymnasium.error.ResetNeeded(
                "step() after the episode terminated: call reset() first"
            )
        command, clipped = self._validated(action)
        self._apply(command)
        mujoco.mj_step(self.model, self.data, self.substeps)
        self._read_state()
        self._diverged = self._divergence()
        terminated = self._diverged is not None
        if terminated:
            # Keep the observation valid for the caller; the episode is over anyway.
            mujoco.mj_resetData(self.model, self.data)
            mujoco.mj_forward(self.model, self.data)
            self._read_state()
        contacts = self._contacts()
        self._after_step(contacts)
        terminated = self._crashed(contacts) or terminated
        info = self._info(contacts, clipped)
        self._readout = self._make_readout(info)
        self._refusal = None
        self._terminated = terminated
        return self._observation(), 0.0, terminated, False, info

    def _validated(self, action) -> tuple[list[float], bool]:
        """The action as floats clipped to the limits, and whether clipping changed it."""
        values = np.asarray(action, dtype=np.float64)
        if values.shape != self.action_space.shape:
            raise ValueError(
                f"action must have shape {self.action_space.shape}, got {values.shape}"
            )
        command = values.tolist()
        if not all(map(math.isfinite, command)):  # a sum could overflow on finite values
            raise ValueError(f"action must be finite, got {command}")
        clipped = [
            -hi if v < -hi else hi if v > hi else v
            for v, hi in zip(command, self._high, strict=True)
        ]
        return clipped, clipped != command

    def render(self) -> np.ndarray | None:
        """The chase camera's image (H, W, 3) uint8 when ``render_mode='rgb_array'``."""
        if self.render_mode != "rgb_array":
            return None
        return self.chase_image()

    @property
    def onboard_camera(self) -> int:
        """Id of the onboard camera in ``model`` (its pose: ``data.cam_xpos/cam_xmat``)."""
        return self._onboard_camera

    def chase_image(self) -> np.ndarray:
        """The chase camera's image (H, W, 3) uint8, whatever the render mode."""
        return self.camera_image(self._chase_camera)

    def onboard_image(self) -> np.ndarray:
        """The forward onboard camera's image (H, W, 3) uint8, whatever the render mode."""
        return self.camera_image(self._onboard_camera)

    def show_pose(self, position, quaternion) -> None:
        """Place the vehicle at ``position`` and ``quaternion`` (w x y z) without a physics
        step, to render it there: a stored run's frames are rendered again from its log."""
        a = self._qpos
        self.data.qpos[a : a + 3] = position
        self.data.qpos[a + 3 : a + 7] = quaternion
        mujoco.mj_forward(self.model, self.data)

    def camera_image(self, camera: int | str) -> np.ndarray:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.height, self.width)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- readouts ---------------------------------------------------------------------------

    @property
    def sim_time(self) -> float:
        return float(self.data.time)

    def readout(self) -> VehicleReadout:
        """The vehicle as of the last ``step`` or ``reset`` (a mode change requested since then
        shows from the next step on, as in the observation)."""
        return self._readout

    def _make_readout(self, info: dict[str, Any]) -> VehicleReadout:
        qpos, qvel = self._pose_state()
        return VehicleReadout(
            tuple(qpos[0:3]),
            tuple(qpos[3:7]),
            tuple(qvel[0:3]),
            tuple(qvel[3:6]),
            self.mode,
            bool(info["armed"]),
            bool(info["airborne"]),
            bool(info["collided"]),
            bool(info["geofence_breach"]),
        )

    def sees(self, point, max_range: float = SIGHT_RANGE) -> bool:
        """Whether ``point`` (world, m) is within ``max_range`` of the onboard camera, inside
        its field of view, and nothing solid is in between (the vehicle itself aside)."""
        camera = self._onboard_camera
        origin = self.data.cam_xpos[camera].copy()
        rotation = self.data.cam_xmat[camera].reshape(3, 3)
        offset = np.asarray(point) - origin
        local = rotation.T @ offset  # camera looks along -z, y up
        depth = -local[2]
        if depth <= 0 or np.linalg.norm(offset) > max_range:
            return False
        half = math.radians(float(self.model.cam_fovy[camera])) / 2
        aspect = self.width / self.height
        if (
            abs(local[1] / depth) > math.tan(half)
            or abs(local[0] / depth) > math.tan(half) * aspect
        ):
            return False
        geom = np.array([-1], dtype=np.int32)
        distance = mujoco.mj_ray(
            self.model,
            self.data,
            origin,
            offset / np.linalg.norm(offset),
            _SIGHT_MASK,
            1,
            self._base_body,
            geom,
        )
        return distance < 0 or distance >= np.linalg.norm(offset) - 0.05

    def _new_data(self) -> None:
        self.data = mujoco.MjData(self.model)
        self._instability_warnings = [self.data.warning[w] for w in _INSTABILITY_WARNINGS]
        self._read_state()

    def _read_state(self) -> None:
        """Cache the free joint's state once per step (every readout below uses it)."""
        a, v = self._qpos, self._dof
        self._joint_speeds = speeds = self.data.qvel.tolist()
        self._state = (self.data.qpos[a : a + 7].tolist(), speeds[v : v + 6])

    def _pose_state(self) -> tuple[list[float], list[float]]:
        """(qpos[7], qvel[6]) of the free joint: position, quaternion (w x y z); world linear
        velocity, body angular velocity. Valid as of the last physics step or reset."""
        return self._state

    def _contacts(self) -> ContactReadout:
        solid, ground_count = self.data.sensordata[self._touch].tolist()
        ground = ground_count > 0
        if solid == 0:
            return ContactReadout(ground, ())
        # Rare path: name what was hit.
        geoms = self.data.contact.geom[: self.data.ncon]
        categories = self._geom_category[geoms]
        involved = (categories == scene_lib.VEHICLE).any(axis=1)
        other = np.where(categories[:, 0] == scene_lib.VEHICLE, geoms[:, 1], geoms[:, 0])[involved]
        other_category = self._geom_category[other]
        hits = other[(other_category == scene_lib.OBSTACLE) | (other_category == scene_lib.WALL)]
        return ContactReadout(ground, tuple(sorted({self.scene.geom_names[g] for g in hits})))

    def _divergence(self) -> str | None:
        for kind, warning in zip(_INSTABILITY_WARNINGS, self._instability_warnings, strict=True):
            if warning.number > 0:
                return (
                    f"physics diverged: MuJoCo reported {kind.name} (a NaN, infinite or "
                    "huge value) and reset the state"
                )
        qpos, qvel = self._state
        if not math.isfinite(sum(qpos) + sum(self._joint_speeds)):  # NaN and inf propagate
            return "physics diverged: non-finite vehicle state"
        lim = STATE_LIMITS
        if max(map(abs, qpos[:3])) > lim.position:
            return f"physics diverged: vehicle beyond {lim.position:g} m"
        if max(map(abs, qvel[:3])) > lim.speed:
            return f"physics diverged: vehicle speed above {lim.speed:g} m/s"
        # Every dof but the root's three linear ones is a rotation (body rates, wheels).
        if max(map(abs, self._joint_speeds[self._dof + 3 :])) > lim.angular_speed:
            return f"physics diverged: rotation faster than {lim.angular_speed:g} rad/s"
        return None

    def _uprightness(self) -> float:
        """World-z component of the body's z axis: 1 upright, 0 on its side, -1 upside down."""
        _, qx, qy, _ = self._state[0][3:7]
        return 1.0 - 2.0 * (qx * qx + qy * qy)

    def _accelerometer_reading(self) -> list[float]:
        limit = STATE_LIMITS.accelerometer
        return [
            -limit if a < -limit else limit if a > limit else a
            for a in self.data.sensordata[self._accelerometer].tolist()
        ]

    def _geofence_breach(self, position: list[float]) -> bool:
        fence = self.world.geofence
        return fence is not None and not fence.contains(*position[:3])

    def _common_info(self, contacts: ContactReadout, clipped: bool) -> dict[str, Any]:
        qpos, _ = self._pose_state()
        return {
            "time": self.sim_time,
            "collided": bool(contacts.collisions),
            "collisions": contacts.collisions,
            "ground_contact": contacts.ground,
            "geofence_breach": self._geofence_breach(qpos),
            "action_clipped": clipped,
            "diverged": self._diverged,
            "refusal": self._refusal,
        }

    def _place(self, start: StartPose) -> None:
        noise = self.reset_noise_scale
        jitter = self.np_random.uniform(-noise, noise, size=3)
        z = self.ground_clearance if start.z is None else start.z
        yaw = start.yaw + float(jitter[2])
        a = self._qpos
        self.data.qpos[a : a + 3] = (start.x + jitter[0], start.y + jitter[1], z)
        self.data.qpos[a + 3 : a + 7] = yaw_to_quat(yaw)
        self._read_state()

    # -- per vehicle ------------------------------------------------------------------------

    ground_clearance: ClassVar[float]  # root height when resting on the floor
    mode: VehicleMode  # the vehicle's current mode

    def _reset_vehicle(self, start: StartPose, options: dict[str, Any]) -> None:
        raise NotImplementedError

    def _apply(self, command: list[float]) -> None:
        raise NotImplementedError

    def _after_step(self, contacts: ContactReadout) -> None:
        """Update vehicle modes from this step's readouts (landing, touchdown...)."""

    def _crashed(self, contacts: ContactReadout) -> bool:
        return False

    def _observation(self) -> np.ndarray:
        raise NotImplementedError

    def _info(self, contacts: ContactReadout, clipped: bool) -> dict[str, Any]:
        raise NotImplementedError
