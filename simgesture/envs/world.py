"""The world a mission happens in, described as data: obstacles, goals, landing pads, geofence.

Everything is a frozen dataclass so a world can be hashed (compiled scenes are cached by it)
and compared. ``World.from_dict`` accepts the plain mapping a scenario file gives.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from typing import Any

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _number(value: Any, where: str) -> float:
    """A finite number (not a string, not a boolean), or an error naming ``where``."""
    if not _is_number(value) or not math.isfinite(value):
        raise ValueError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _vec(value: Any, length: int, where: str) -> tuple[float, ...]:
    try:
        items = tuple(value)
    except TypeError:
        raise ValueError(f"{where}: expected {length} numbers, got {value!r}") from None
    if len(items) != length or not all(_is_number(v) and math.isfinite(v) for v in items):
        raise ValueError(f"{where}: expected {length} finite numbers, got {value!r}")
    return tuple(float(v) for v in items)


def _positive(value: Any, where: str) -> float:
    number = _number(value, where)
    if not number > 0:
        raise ValueError(f"{where}: must be a positive number, got {value!r}")
    return number


def _check_fence_order(lower: Vec3, upper: Vec3, where: str) -> None:
    bad = [axis for axis, lo, hi in zip("xyz", lower, upper, strict=True) if not lo < hi]
    if bad:
        raise ValueError(
            f"{where}: lower {list(lower)} must be below upper {list(upper)} on "
            f"every axis (not on {', '.join(bad)})"
        )


def _show(point: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in point) + ")"


@dataclass(frozen=True)
class BoxObstacle:
    """A solid box in the world: ``center`` is its centre, ``half_size`` its half-extents."""

    name: str
    center: Vec3
    half_size: Vec3
    yaw: float = 0.0


@dataclass(frozen=True)
class CylinderObstacle:
    """A vertical solid cylinder standing on the floor at (x, y)."""

    name: str
    xy: Vec2
    radius: float
    height: float


@dataclass(frozen=True)
class GoalMarker:
    """A visual waypoint or target, reached within ``radius`` of ``position``."""

    name: str
    position: Vec3
    radius: float = 0.3


@dataclass(frozen=True)
class LandingPad:
    """A flat pad on the floor, collidable, to land on."""

    name: str
    xy: Vec2
    radius: float = 0.5


@dataclass(frozen=True)
class Geofence:
    """An axis-aligned box the vehicle must stay inside; leaving it is a breach (not a wall)."""

    lower: Vec3
    upper: Vec3

    def __post_init__(self) -> None:
        _check_fence_order(self.lower, self.upper, "geofence")

    def contains(self, x: float, y: float, z: float) -> bool:
        lo, hi = self.lower, self.upper
        return lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]


WALL_HALF_THICKNESS = 0.1
"""m: half the thickness of the arena's boundary walls, which stand just outside the floor."""


@dataclass(frozen=True)
class World:
    """The arena (a square floor with boundary walls) and what stands in it."""

    arena_half_size: float = 10.0
    wall_height: float = 0.6
    boxes: tuple[BoxObstacle, ...] = ()
    cylinders: tuple[CylinderObstacle, ...] = ()
    goals: tuple[GoalMarker, ...] = ()
    landing_pads: tuple[LandingPad, ...] = ()
    geofence: Geofence | None = None

    def __post_init__(self) -> None:
        names = [o.name for o in (*self.boxes, *self.cylinders, *self.goals, *self.landing_pads)]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"world: names must be unique, repeated: {', '.join(duplicates)}")
        places = [(f"goal {g.name!r}", g.position) for g in self.goals] + [
            (f"landing pad {p.name!r}", p.xy) for p in self.landing_pads
        ]
        for what, point in places:
            self.check_inside(point, f"world: {what}")

    def in_arena(self, x: float, y: float) -> bool:
        """Whether (x, y) lies on the floor, inside the boundary walls."""
        half = self.arena_half_size
        return abs(x) < half and abs(y) < half

    def check_in_arena(self, point: tuple[float, ...], what: str) -> None:
        """Raise ``ValueError`` naming ``what`` unless ``point`` (x, y, ...) is in the arena."""
        if not self.in_arena(point[0], point[1]):
            raise ValueError(
                f"{what} at {_show(point)} is outside the arena "
                f"(|x|, |y| < {self.arena_half_size:g} m)"
            )

    def check_inside(self, point: tuple[float, ...], what: str) -> None:
        """Raise ``ValueError`` naming ``what`` unless ``point`` (x, y[, z]) is inside the
        arena and, when there is one, the geofence (z is checked only when given)."""
        self.check_in_arena(point, what)
        fence = self.geofence
        if fence is None:
            return
        axes = range(len(point))
        if not all(fence.lower[i] <= point[i] <= fence.upper[i] for i in axes):
            n = len(point)
            raise ValueError(
                f"{what} at {_show(point)} is outside the geofence "
                f"{_show(fence.lower[:n])}–{_show(fence.upper[:n])}"
            )

    def obstacle_at(self, point: tuple[float, ...], clearance: float = 0.0) -> str | None:
        """The name of an obstacle within ``clearance`` of ``point`` (x, y[, z]; without z,
        anywhere in its height), or None."""
        x, y = point[0], point[1]
        z = point[2] if len(point) > 2 else None
        for box in self.boxes:
            c, s = math.cos(box.yaw), math.sin(box.yaw)
            dx, dy = x - box.center[0], y - box.center[1]
            local = (c * dx + s * dy, -s * dx + c * dy)
            inside = all(
                abs(v) <= h + clearance for v, h in zip(local, box.half_size, strict=False)
            )
            if inside and (z is None or abs(z - box.center[2]) <= box.half_size[2] + clearance):
                return box.name
        for cylinder in self.cylinders:
            near = math.hypot(x - cylinder.xy[0], y - cylinder.xy[1]) <= cylinder.radius + clearance
            if near and (z is None or z <= cylinder.height + clearance):
                return cylinder.name
        return None

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "world") -> World:
        """Build a world from a plain mapping (as read from TOML), naming any bad field."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{where}: unknown keys {unknown}; expected some of {sorted(known)}")

        def items(key: str) -> list[dict[str, Any]]:
            value = data.get(key, [])
            if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
                raise ValueError(f"{where}.{key}: expected a list of tables")
            return value

        def check_keys(item: dict[str, Any], allowed: set[str], at: str) -> None:
            extra = sorted(set(item) - allowed)
            if extra:
                raise ValueError(f"{at}: unknown keys {extra}; expected some of {sorted(allowed)}")
            if "name" not in item:
                raise ValueError(f"{at}: missing 'name'")

        boxes, cylinders, goals, pads = [], [], [], []
        for i, b in enumerate(items("boxes")):
            at = f"{where}.boxes[{i}]"
            check_keys(b, {"name", "center", "half_size", "yaw"}, at)
            boxes.append(
                BoxObstacle(
                    str(b["name"]),
                    _vec(b.get("center"), 3, f"{at}.center"),
                    _vec(b.get("half_size"), 3, f"{at}.half_size"),
                    _number(b.get("yaw", 0.0), f"{at}.yaw"),
                )
            )
        for i, c in enumerate(items("cylinders")):
            at = f"{where}.cylinders[{i}]"
            check_keys(c, {"name", "xy", "radius", "height"}, at)
            cylinders.append(
                CylinderObstacle(
                    str(c["name"]),
                    _vec(c.get("xy"), 2, f"{at}.xy"),
                    _positive(c.get("radius"), f"{at}.radius"),
                    _positive(c.get("height"), f"{at}.height"),
                )
            )
        for i, g in enumerate(items("goals")):
            at = f"{where}.goals[{i}]"
            check_keys(g, {"name", "position", "radius"}, at)
            goals.append(
                GoalMarker(
                    str(g["name"]),
                    _vec(g.get("position"), 3, f"{at}.position"),
                    _positive(g.get("radius", 0.3), f"{at}.radius"),
                )
            )
        for i, p in enumerate(items("landing_pads")):
            at = f"{where}.landing_pads[{i}]"
            check_keys(p, {"name", "xy", "radius"}, at)
            pads.append(
                LandingPad(
                    str(p["name"]),
                    _vec(p.get("xy"), 2, f"{at}.xy"),
                    _positive(p.get("radius", 0.5), f"{at}.radius"),
                )
            )
        geofence = None
        if "geofence" in data:
            gf = data["geofence"]
            if not isinstance(gf, dict) or set(gf) != {"lower", "upper"}:
                raise ValueError(f"{where}.geofence: expected a table with 'lower' and 'upper'")
            lower = _vec(gf["lower"], 3, f"{where}.geofence.lower")
            upper = _vec(gf["upper"], 3, f"{where}.geofence.upper")
            _check_fence_order(lower, upper, f"{where}.geofence")
            geofence = Geofence(lower, upper)
        return cls(
            arena_half_size=_positive(
                data.get("arena_half_size", 10.0), f"{where}.arena_half_size"
            ),
            wall_height=_positive(data.get("wall_height", 0.6), f"{where}.wall_height"),
            boxes=tuple(boxes),
            cylinders=tuple(cylinders),
            goals=tuple(goals),
            landing_pads=tuple(pads),
            geofence=geofence,
        )


@dataclass(frozen=True)
class StartPose:
    """Where a vehicle starts: on the floor at (x, y) unless ``z`` is given; heading ``yaw``."""

    x: float = 0.0
    y: float = 0.0
    z: float | None = None
    yaw: float = 0.0

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "start") -> StartPose:
        unknown = sorted(set(data) - {"x", "y", "z", "yaw"})
        if unknown:
            raise ValueError(f"{where}: unknown keys {unknown}; expected some of x, y, z, yaw")
        return cls(**{k: _number(v, f"{where}.{k}") for k, v in data.items()})
