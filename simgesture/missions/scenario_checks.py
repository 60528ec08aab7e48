"""What a scenario's values mean, checked when it is loaded (before any run starts): times,
rates, speeds and altitudes positive; probabilities and limits in range; the recognition hop a
whole number of control steps; the start, goals, pads and operator inside the arena and the
geofence. Every error names the key."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from simgesture.envs.registration import CONTROL_RATE_HZ
from simgesture.missions.recognizers import RecognizerChoice

CONTROL_STEP_S = 1.0 / CONTROL_RATE_HZ
MAX_TIME_LIMIT_S = 3600.0  # s: the longest mission
VEHICLE_CLEARANCE_M = 0.2  # m: the start must be this far from an obstacle
OPERATOR_RADIUS_M = 0.3  # m: where the operator stands, nothing may stand

# Keys that may be zero; every other number of these sections must be positive.
_MAY_BE_ZERO = {
    "operator": {"reaction_time_s", "participant_seed"},
    "recognizer": {"delay_s", "refractory_s"},
    "success": {"max_collisions", "max_geofence_breaches", "min_operator_distance"},
    "commander": {"geofence_margin", "fence_lag_s", "min_altitude", "standoff"},
}
# Keys of any sign (a negative min_margin asks for the checkpoint's own margins), or whose
# range is checked on its own.
_ANY_SIGN = {"operator": {"yaw"}, "recognizer": {"min_margin", "min_probability"}}


def control_steps(hop_s: float, where: str = "recognizer.hop_s") -> int:
    """The control steps in one recognition hop: it must be a whole, positive number."""
    steps = round(hop_s / CONTROL_STEP_S)
    if steps < 1 or not math.isclose(steps * CONTROL_STEP_S, hop_s, rel_tol=1e-6):
        raise ValueError(
            f"{where}: must be a positive multiple of the control step "
            f"{CONTROL_STEP_S:g} s, got {hop_s!r}"
        )
    return steps


def check_numbers(section: str, spec: Any) -> None:
    """Each number of a spec dataclass positive (or non-negative, or of any sign, as the
    tables above say)."""
    zero_ok, any_sign = _MAY_BE_ZERO.get(section, set()), _ANY_SIGN.get(section, set())
    for f in fields(spec):
        value = getattr(spec, f.name)
        if isinstance(value, bool) or not isinstance(value, int | float) or f.name in any_sign:
            continue
        if value < 0 or (value == 0 and f.name not in zero_ok):
            least = "at least 0" if f.name in zero_ok else "positive"
            raise ValueError(f"{section}.{f.name}: must be {least}, got {value!r}")


def recognizer_choice(kind: str, require_files: bool = True) -> RecognizerChoice:
    """``recognizer.kind``, parsed (its files checked, unless not ``require_files``); an error
    naming the key otherwise."""
    try:
        return RecognizerChoice.parse(kind, require_files)
    except (ValueError, OSError) as error:
        raise ValueError(f"recognizer.kind: {error}") from None


def check_recognizer(spec: Any) -> None:
    """The recogniser's hop, probability floor and agreement rule (its kind is parsed, so
    checked, by ``recognizer_choice``)."""
    check_numbers("recognizer", spec)
    control_steps(spec.hop_s)
    if not 0.0 <= spec.min_probability < 1.0:
        raise ValueError(
            f"recognizer.min_probability: must be in [0, 1), got {spec.min_probability!r}"
        )
    k, n = spec.agreement
    if not 1 <= k <= n:
        raise ValueError(
            f"recognizer.agreement: [k, n] (k of the last n windows) needs "
            f"1 <= k <= n, got [{k}, {n}]"
        )


def check_commander(settings: Any) -> None:
    """The commander's speeds, rates, times and distances; Slow Down's floor at most 1."""
    check_numbers("commander", settings)
    if settings.speed_floor > 1:
        raise ValueError(f"commander.speed_floor: must be at most 1, got {settings.speed_floor}")


def check_watchdog(commander: Any, recognizer: Any) -> None:
    """The watchdog must outlast a hop, or it would hold the vehicle between every two."""
    if not commander.watchdog_s > recognizer.hop_s:
        raise ValueError(
            f"commander.watchdog_s: must be longer than recognizer.hop_s ({recognizer.hop_s:g} "
            f"s), got {commander.watchdog_s:g}: verdicts arrive once a hop"
        )


def check_operator(operator: Any) -> None:
    """The operator's times and seed; a script's steps in time order (a step out of order
    would hold up every later one)."""
    check_numbers("operator", operator)
    for i, step in enumerate(operator.script):
        if step.at < 0:
            raise ValueError(f"operator.script[{i}].at: must be at least 0, got {step.at!r}")
        if i and step.at < operator.script[i - 1].at:
            raise ValueError(
                f"operator.script[{i}].at: {step.at:g} s comes before the step above it "
                f"({operator.script[i - 1].at:g} s); list the steps in time order"
            )


def check_time_limit(time_limit_s: float) -> None:
    """A mission always ends: its time limit is finite, positive and at most an hour."""
    if not (math.isfinite(time_limit_s) and 0 < time_limit_s <= MAX_TIME_LIMIT_S):
        raise ValueError(
            f"time_limit_s: must be positive and at most {MAX_TIME_LIMIT_S:g} s (a mission "
            f"always ends; its recording stays bounded), got {time_limit_s!r}"
        )


def check_places(world: Any, start: Any, operator: Any, scenario: dict[str, Any]) -> None:
    """The start and the operator inside the arena and, the start, inside the geofence (the
    world itself checks its goals and pads); nothing where an obstacle stands; the operator
    off the start; the heights the quadrotor flies at inside the fence (``scenario``: the
    vehicle, the mission, the success criteria and the commander's settings)."""
    xyz = (start.x, start.y) if start.z is None else (start.x, start.y, start.z)
    world.check_inside(xyz, "start")
    world.check_in_arena(operator.position, "operator.position")
    for what, point, clearance in (
        ("start", xyz, VEHICLE_CLEARANCE_M),
        ("operator.position", operator.position, OPERATOR_RADIUS_M),
        *((f"world: goal {g.name!r}", g.position, 0.0) for g in world.goals),
    ):
        inside = world.obstacle_at(point, clearance)
        if inside is not None:
            raise ValueError(f"{what} at {_show(point)} is inside the obstacle {inside!r}")
    apart = math.dist(operator.position, xyz[:2])
    needed = scenario["success"].min_operator_distance
    if apart <= needed:
        raise ValueError(
            f"operator.position: {apart:.2f} m from the start, within "
            f"success.min_operator_distance ({needed:g} m): the mission would fail at once"
        )
    fence = world.geofence
    if scenario["vehicle"] == "quadrotor" and fence is not None:
        for what, height in (
            ("mission.cruise_altitude", scenario["mission"].cruise_altitude),
            ("commander.takeoff_height", scenario["commander"].takeoff_height),
        ):
            if not fence.lower[2] < height < fence.upper[2]:
                raise ValueError(
                    f"{what}: {height:g} m is outside the geofence's heights "
                    f"({fence.lower[2]:g}–{fence.upper[2]:g} m)"
                )


def _show(point: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in point) + ")"
