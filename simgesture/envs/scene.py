"""Scene composition with ``dm_control.mjcf``: arena + one vehicle + the world's objects.

The vehicle file holds only the vehicle; this module adds the free joint on its attachment
frame, the floor, light, boundary walls, obstacles, goal markers, landing pads and geofence, and
compiles the result. ``Scene`` keeps the compiled model with the ids the envs read every step.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf

from simgesture.envs import constants as names
from simgesture.envs.world import WALL_HALF_THICKNESS, World
from simgesture.paths import asset_path

# Geom categories, for classifying contacts with one array lookup.
OTHER, VEHICLE, FLOOR, WALL, OBSTACLE, PAD = range(6)

# Geom groups (MuJoCo's ``group``): the vehicles' visual-only geoms (assets/*/*.xml), their
# collision geoms, and the geofence's faint box.
VISUAL_GROUP = 2
COLLISION_GROUP = 3
GEOFENCE_GROUP = 4


@dataclass(frozen=True)
class VehicleSpec:
    """Which vehicle file to attach and how to simulate it."""

    name: str
    xml: tuple[str, ...]
    timestep: float
    integrator: str = "implicitfast"


@dataclass(frozen=True)
class Scene:
    """A compiled scene and the ids the env reads each step."""

    model: mujoco.MjModel
    vehicle: str
    geom_category: np.ndarray  # (ngeom,) int8, one of the category constants above
    geom_names: tuple[str, ...]
    root_joint_qposadr: int
    root_joint_dofadr: int
    touch_sensors: slice  # sensordata of the contact sensors, in TOUCH_SENSORS order

    def id(self, kind: mujoco.mjtObj, name: str) -> int:
        """Id of a vehicle element (``name`` without the vehicle prefix); raises if absent."""
        full = f"{self.vehicle}/{name}"
        index = mujoco.mj_name2id(self.model, kind, full)
        if index < 0:
            raise KeyError(f"scene has no {kind.name} named {full!r}")
        return index


def _add_arena(root: mjcf.RootElement, world: World) -> None:
    root.visual.headlight.ambient = [0.35, 0.35, 0.35]
    root.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    root.visual.quality.shadowsize = 0  # shadows cost ~7x in CPU rendering
    getattr(root.visual, "global").offwidth = 1280
    getattr(root.visual, "global").offheight = 960
    grid = root.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width=256,
        height=256,
        rgb1=[0.32, 0.36, 0.40],
        rgb2=[0.26, 0.30, 0.34],
    )
    floor_material = root.asset.add(
        "material", name="floor", texture=grid, texrepeat=[1, 1], texuniform=True, reflectance=0
    )
    root.asset.add(
        "texture",
        name="sky",
        type="skybox",
        builtin="gradient",
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.95, 0.95, 1.0],
        width=64,
        height=64,
    )
    half = world.arena_half_size
    root.worldbody.add(
        "light",
        name="sun",
        pos=[0, 0, 8],
        dir=[0.2, 0.2, -1],
        directional=True,
        castshadow=False,
        diffuse=[0.6, 0.6, 0.6],
    )
    root.worldbody.find("body", names.GROUND_BODY).add(
        "geom",
        name=names.FLOOR,
        type="plane",
        size=[half, half, 0.1],
        material=floor_material,
        friction=[1.0, 0.02, 0.001],
    )
    thickness, height = WALL_HALF_THICKNESS, world.wall_height
    boundary = root.worldbody.find("body", names.SOLID_BODY)
    offset, z = half + thickness, height / 2
    long_side, short_side = [half + 2 * thickness, thickness, z], [thickness, half, z]
    for label, pos, size in (
        ("north", [0, offset, z], long_side),
        ("south", [0, -offset, z], long_side),
        ("east", [offset, 0, z], short_side),
        ("west", [-offset, 0, z], short_side),
    ):
        boundary.add(
            "geom",
            name=names.WALL_PREFIX + label,
            type="box",
            pos=pos,
            size=size,
            rgba=[0.55, 0.5, 0.45, 1],
        )


def _add_world_objects(root: mjcf.RootElement, world: World) -> None:
    obstacles = root.worldbody.find("body", names.SOLID_BODY)
    pads = root.worldbody.find("body", names.GROUND_BODY)
    for box in world.boxes:
        obstacles.add(
            "geom",
            name=names.OBSTACLE_PREFIX + box.name,
            type="box",
            pos=list(box.center),
            size=list(box.half_size),
            euler=[0, 0, box.yaw],
            rgba=[0.75, 0.35, 0.2, 1],
        )
    for cyl in world.cylinders:
        obstacles.add(
            "geom",
            name=names.OBSTACLE_PREFIX + cyl.name,
            type="cylinder",
            pos=[cyl.xy[0], cyl.xy[1], cyl.height / 2],
            size=[cyl.radius, cyl.height / 2],
            rgba=[0.8, 0.6, 0.15, 1],
        )
    for goal in world.goals:
        root.worldbody.add(
            "site",
            name=names.GOAL_PREFIX + goal.name,
            type="sphere",
            pos=list(goal.position),
            size=[goal.radius],
            rgba=[0.1, 0.8, 0.3, 0.35],
        )
    for pad in world.landing_pads:
        pads.add(
            "geom",
            name=names.PAD_PREFIX + pad.name,
            type="cylinder",
            pos=[pad.xy[0], pad.xy[1], 0.005],
            size=[pad.radius, 0.005],
            rgba=[0.2, 0.2, 0.25, 1],
            friction=[1.0, 0.02, 0.001],
        )
    if world.geofence is not None:
        lo, hi = np.array(world.geofence.lower), np.array(world.geofence.upper)
        # A faint, non-colliding box: the fence is a rule, not a wall.
        root.worldbody.add(
            "geom",
            name=names.GEOFENCE,
            type="box",
            pos=list((lo + hi) / 2),
            size=list((hi - lo) / 2),
            contype=0,
            conaffinity=0,
            group=GEOFENCE_GROUP,
            rgba=[1.0, 0.2, 0.2, 0.04],
        )


def _add_contact_sensors(root: mjcf.RootElement, vehicle: mjcf.Element) -> None:
    """Count the vehicle's contacts with solid objects and with the ground."""
    for sensor_name, body in (
        (names.TOUCH_SOLID, names.SOLID_BODY),
        (names.TOUCH_GROUND, names.GROUND_BODY),
    ):
        root.sensor.add("contact", name=sensor_name, subtree1=vehicle, body2=body, data="found")


def _categorise(model: mujoco.MjModel, vehicle: str) -> np.ndarray:
    prefixes = (
        (f"{vehicle}/", VEHICLE),
        (names.WALL_PREFIX, WALL),
        (names.OBSTACLE_PREFIX, OBSTACLE),
        (names.PAD_PREFIX, PAD),
    )
    category = np.full(model.ngeom, OTHER, dtype=np.int8)
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name == names.FLOOR:
            category[g] = FLOOR
        for prefix, value in prefixes:
            if name.startswith(prefix):
                category[g] = value
    return category


@functools.lru_cache(maxsize=16)
def compose_scene(vehicle: VehicleSpec, world: World) -> Scene:
    """Compile the scene for ``vehicle`` in ``world`` (cached: worlds are hashable values)."""
    root = mjcf.RootElement(model=f"{vehicle.name}_scene")
    root.option.timestep = vehicle.timestep
    root.option.integrator = vehicle.integrator
    # Static bodies that group the scene's geoms, so that two contact sensors (counted in C)
    # tell the env what the vehicle touches without a Python loop over contacts.
    root.worldbody.add("body", name=names.GROUND_BODY)
    root.worldbody.add("body", name=names.SOLID_BODY)
    _add_arena(root, world)
    _add_world_objects(root, world)
    model_file = asset_path(*vehicle.xml)
    if not model_file.is_file():
        raise FileNotFoundError(f"vehicle model not found: {model_file}")
    frame = root.attach(mjcf.from_path(str(model_file)))
    frame.add("freejoint", name=names.ROOT_JOINT)
    _add_contact_sensors(root, frame)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    joint_name = f"{vehicle.name}/{names.ROOT_JOINT}/"
    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
    first = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, names.TOUCH_SENSORS[0])
    start = int(model.sensor_adr[first])
    return Scene(
        model=model,
        touch_sensors=slice(start, start + len(names.TOUCH_SENSORS)),
        vehicle=vehicle.name,
        geom_category=_categorise(model, vehicle.name),
        geom_names=tuple(model.geom(g).name for g in range(model.ngeom)),
        root_joint_qposadr=int(model.jnt_qposadr[joint]),
        root_joint_dofadr=int(model.jnt_dofadr[joint]),
    )
