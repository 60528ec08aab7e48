"""World descriptions and scene composition."""

import mujoco
import pytest

from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.scene import OBSTACLE, PAD, compose_scene
from simgesture.envs.world import World

WORLD = {
    "arena_half_size": 6.0,
    "boxes": [{"name": "crate", "center": [2, 0, 0.5], "half_size": [0.5, 0.5, 0.5]}],
    "cylinders": [{"name": "pole", "xy": [-2, 1], "radius": 0.2, "height": 2.0}],
    "goals": [{"name": "wp1", "position": [1, 1, 1.5]}],
    "landing_pads": [{"name": "home", "xy": [0, 0]}],
    "geofence": {"lower": [-5, -5, 0], "upper": [5, 5, 3]},
}


def test_world_from_dict_builds_every_object_into_the_scene():
    world = World.from_dict(WORLD)
    scene = compose_scene(QuadrotorEnv.vehicle, world)
    model = scene.model
    for kind, name in (
        (mujoco.mjtObj.mjOBJ_GEOM, "obstacle_crate"),
        (mujoco.mjtObj.mjOBJ_GEOM, "obstacle_pole"),
        (mujoco.mjtObj.mjOBJ_GEOM, "pad_home"),
        (mujoco.mjtObj.mjOBJ_GEOM, "geofence"),
        (mujoco.mjtObj.mjOBJ_SITE, "goal_wp1"),
    ):
        assert mujoco.mj_name2id(model, kind, name) >= 0, name
    categories = {scene.geom_names[g]: c for g, c in enumerate(scene.geom_category)}
    assert categories["obstacle_pole"] == OBSTACLE and categories["pad_home"] == PAD
    assert compose_scene(QuadrotorEnv.vehicle, World.from_dict(WORLD)) is scene  # cached


def test_reset_options_can_change_the_world():
    env = QuadrotorEnv()
    env.reset(seed=0, options={"world": WORLD, "start": {"x": 0.0, "y": 0.0}})
    assert mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_crate") >= 0
    _, info = env.reset(seed=0, options={"world": World()})
    assert mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_crate") < 0
    assert info["ground_contact"]


@pytest.mark.parametrize(
    "change, message",
    [
        (
            {"boxes": [{"name": "b", "center": [0, 0], "half_size": [1, 1, 1]}]},
            r"boxes\[0\].center",
        ),
        ({"cylinders": [{"name": "c", "xy": [0, 0], "radius": -1, "height": 1}]}, "radius"),
        ({"goals": [{"name": "g", "position": [0, 0, "x"]}]}, r"goals\[0\].position"),
        ({"colour": "red"}, "unknown keys"),
        (
            {"boxes": [{"name": "b", "center": [0, 0, 0], "half_size": [1, 1, 1], "mass": 3}]},
            "mass",
        ),
        ({"geofence": {"lower": [0, 0, 0]}}, "geofence"),
        (
            {"goals": [{"name": "a", "position": [0, 0, 1]}, {"name": "a", "position": [1, 0, 1]}]},
            "unique",
        ),
        ({"arena_half_size": "big"}, "world.arena_half_size: expected a finite number, got 'big'"),
        ({"arena_half_size": True}, "world.arena_half_size: expected a finite number, got True"),
        (
            {"boxes": [{"name": "b", "center": [0, 0, 1], "half_size": [1, 1, 1], "yaw": "x"}]},
            r"world.boxes\[0\].yaw: expected a finite number",
        ),
        (
            {"geofence": {"lower": [-5, 5, 0], "upper": [5, -5, 3]}},
            r"world.geofence: lower \[-5.0, 5.0, 0.0\] must be below upper \[5.0, -5.0, 3.0\] on "
            r"every axis \(not on y\)",
        ),
        ({"geofence": {"lower": [-5, -5, 3], "upper": [5, 5, 3]}}, r"world.geofence: .*not on z"),
        (
            {"goals": [{"name": "far", "position": [7, 0, 1]}]},
            r"world: goal 'far' at \(7, 0, 1\) is outside the arena \(\|x\|, \|y\| < 6 m\)",
        ),
        (
            {"goals": [{"name": "high", "position": [0, 0, 3.5]}]},
            r"world: goal 'high' at \(0, 0, 3.5\) is outside the geofence "
            r"\(-5, -5, 0\)–\(5, 5, 3\)",
        ),
        (
            {"landing_pads": [{"name": "pad", "xy": [-6, 0]}]},
            r"world: landing pad 'pad' at \(-6, 0\) is outside the arena",
        ),
        (
            {"landing_pads": [{"name": "pad", "xy": [0, 5.5]}]},
            r"world: landing pad 'pad' at \(0, 5.5\) is outside the geofence \(-5, -5\)–\(5, 5\)",
        ),
    ],
)
def test_bad_world_descriptions_name_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        World.from_dict({**WORLD, **change})
