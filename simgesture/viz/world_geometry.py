"""The static 3D world of a recording: floor, walls, obstacles, goals, pads, geofence and
operator, as the archetypes to log under each ``world/...`` entity."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from simgesture.envs.world import WALL_HALF_THICKNESS
from simgesture.viz.checks import path_part

if TYPE_CHECKING:
    from simgesture.envs.world import World

_FLOOR = (150, 150, 150, 255)
_WALL = (140, 128, 115, 255)
_OBSTACLE = (120, 110, 170, 255)
_GOAL = (40, 200, 80, 255)
_PAD = (230, 170, 40, 255)
_FENCE = (230, 80, 60, 255)
_OPERATOR = (60, 140, 230, 255)


def world_entities(
    world: World, operator_xy: tuple[float, float], operator_yaw: float
) -> Iterator[tuple[str, Any]]:
    """Each static world entity's path and archetype (the operator has two), in the order
    they are logged."""
    half, height, wall = world.arena_half_size, world.wall_height, WALL_HALF_THICKNESS
    corners = [
        [-half, -half, 0.0],
        [half, -half, 0.0],
        [half, half, 0.0],
        [-half, half, 0.0],
        [-half, -half, 0.0],
    ]
    yield "world/floor", rr.LineStrips3D([corners], colors=[_FLOOR], radii=0.02)
    offset, z = half + wall, height / 2
    yield (
        "world/walls",
        rr.Boxes3D(
            centers=[[0, offset, z], [0, -offset, z], [offset, 0, z], [-offset, 0, z]],
            half_sizes=[[half + 2 * wall, wall, z]] * 2 + [[wall, half, z]] * 2,
            labels=["north", "south", "east", "west"],
            colors=[_WALL],
            fill_mode=rr.components.FillMode.Solid,
            show_labels=False,
        ),
    )
    for box in world.boxes:
        yield (
            f"world/obstacles/{path_part(box.name)}",
            rr.Boxes3D(
                centers=[box.center],
                half_sizes=[box.half_size],
                rotation_axis_angles=[rr.RotationAxisAngle(axis=(0, 0, 1), radians=box.yaw)],
                labels=[box.name],
                colors=[_OBSTACLE],
                fill_mode=rr.components.FillMode.Solid,
            ),
        )
    for cyl in world.cylinders:
        yield (
            f"world/obstacles/{path_part(cyl.name)}",
            rr.Cylinders3D(
                centers=[[cyl.xy[0], cyl.xy[1], cyl.height / 2]],
                lengths=[cyl.height],
                radii=[cyl.radius],
                labels=[cyl.name],
                colors=[_OBSTACLE],
                fill_mode=rr.components.FillMode.Solid,
            ),
        )
    for goal in world.goals:
        yield (
            f"world/goals/{path_part(goal.name)}",
            rr.Ellipsoids3D(
                centers=[goal.position],
                half_sizes=[[goal.radius] * 3],
                labels=[goal.name],
                colors=[_GOAL],
                fill_mode=rr.components.FillMode.MajorWireframe,
            ),
        )
    for pad in world.landing_pads:
        yield (
            f"world/pads/{path_part(pad.name)}",
            rr.Cylinders3D(
                centers=[[pad.xy[0], pad.xy[1], 0.005]],
                lengths=[0.01],
                radii=[pad.radius],
                labels=[pad.name],
                colors=[_PAD],
                fill_mode=rr.components.FillMode.Solid,
            ),
        )
    if world.geofence is not None:
        lo, hi = np.array(world.geofence.lower), np.array(world.geofence.upper)
        yield (
            "world/geofence",
            rr.Boxes3D(
                centers=[(lo + hi) / 2],
                half_sizes=[(hi - lo) / 2],
                labels=["geofence"],
                colors=[_FENCE],
                fill_mode=rr.components.FillMode.MajorWireframe,
                show_labels=False,
            ),
        )
    x, y = float(operator_xy[0]), float(operator_xy[1])
    heading = [math.cos(operator_yaw) * 0.6, math.sin(operator_yaw) * 0.6, 0.0]
    yield (
        "world/operator",
        rr.Capsules3D(
            lengths=[1.1],
            radii=[0.18],
            translations=[[x, y, 0.2]],
            labels=["operator"],
            colors=[_OPERATOR],
        ),
    )
    yield (
        "world/operator",
        rr.Arrows3D(origins=[[x, y, 0.02]], vectors=[heading], colors=[_OPERATOR]),
    )
