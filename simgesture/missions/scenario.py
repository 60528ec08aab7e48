"""Scenario files (TOML): the world, the operator, the goals, the time limit, the command policy,
the recogniser defaults and the success criteria — validated with errors that name the key."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from simgesture.envs.world import StartPose, World
from simgesture.missions import scenario_checks as checks
from simgesture.missions.recognizers import RecognizerSpec
from simgesture.recognition.decisions.rules import RULES
from simgesture.streams.faults import NO_FAULTS, FaultSet
from simgesture.streams.types import DEVICE_SETS
from simgesture.teleop.commander import CommanderSettings, Policy
from simgesture.vocabulary import Gesture, Vehicle


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the key."""


@dataclass(frozen=True)
class ScriptedGesture:
    at: float  # s: when the operator starts performing it (or as soon as free after)
    gesture: Gesture


@dataclass(frozen=True)
class OperatorSpec:
    kind: str = "reactive"  # "scripted" or "reactive"
    position: tuple[float, float] = (0.0, 0.0)  # m: where the operator stands (x, y)
    yaw: float = 0.0  # rad: the way the operator faces
    participant_seed: int = 1000  # a style the bundled recogniser was not trained on
    reaction_time_s: float = 0.8  # s from seeing a need to starting the gesture
    # what the synthetic operator wears: "marshalling" (a watch and a glove on each arm),
    # "phone-right" or "phone-left" (a phone held in that hand)
    devices: str = "marshalling"
    script: tuple[ScriptedGesture, ...] = ()  # scripted operator: [[operator.script]] steps


@dataclass(frozen=True)
class MissionSpec:
    waypoints: tuple[str, ...] = ()  # goal names, in order
    photo_targets: tuple[str, ...] = ()  # goal names to photograph
    land_on: str | None = None  # a landing pad name the vehicle must finish on
    emergency: tuple[str, ...] = ()  # gestures the operator must get obeyed mid-mission
    cruise_altitude: float = 1.5  # m: the height the quadrotor operator flies at


@dataclass(frozen=True)
class SuccessSpec:
    """What a finished mission (every goal done, the vehicle landed and disarmed or stopped)
    must also keep to for success; any safety event fails it too (``missions.scoring``)."""

    max_collisions: int = 0  # collisions a successful mission may have
    max_geofence_breaches: int = 0  # times it may leave the geofence
    min_operator_distance: float = 1.0  # m


@dataclass(frozen=True)
class Scenario:
    name: str
    vehicle: Vehicle
    time_limit_s: float
    world: World
    start: StartPose
    operator: OperatorSpec
    recognizer: RecognizerSpec
    mission: MissionSpec
    success: SuccessSpec
    commander: CommanderSettings
    description: str = ""
    seed: int = 0
    faults: FaultSet = NO_FAULTS  # sensor faults every run of it has (``[[faults]]``)
    path: str = field(default="", compare=False)
    text: str = field(default="", compare=False, repr=False)  # the file as read: a run log keeps it


# How a mission ends follows from the vehicle (missions.episode): the quadrotor lands and
# disarms, the rover stops. Files may still say so in ``mission.finish``; it must agree.
_FINISH = {Vehicle.QUADROTOR: "land", Vehicle.ROVER: "stop"}

_TOP = {
    "name",
    "description",
    "vehicle",
    "time_limit_s",
    "seed",
    "policy",
    "world",
    "start",
    "operator",
    "recognizer",
    "mission",
    "success",
    "commander",
    "faults",
}


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario not found: {path}")
    try:
        text = path.read_text()
    except UnicodeDecodeError as error:
        raise ScenarioError(f"{path}: not valid TOML ({error})") from None
    return scenario_from_text(text, str(path))


def scenario_from_text(text: str, path: str, require_files: bool = True) -> Scenario:
    """A scenario from the text of its file (``path`` names it, as ``load_scenario``'s
    argument would): how a run log's scenario is read back. ``require_files=False`` does not
    look for the recogniser's checkpoint (scoring a stored run needs none)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{path}: not valid TOML ({error})") from None
    try:
        return dataclasses.replace(_scenario(data, path, require_files), text=text)
    except (ValueError, TypeError) as error:
        raise ScenarioError(f"{path}: {error}") from None


def _check(table: Any, allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ValueError(f"{where}: expected a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; expected some of {sorted(allowed)}")
    return table


def _typed(value: Any, kind: type | tuple[type, ...], where: str) -> Any:
    if isinstance(value, bool) and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        raise ValueError(f"{where}: expected {_kind_name(kind)}, got a boolean")
    if not isinstance(value, kind):
        raise ValueError(f"{where}: expected {_kind_name(kind)}, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where}: must be finite, got {value!r}")
    return value


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(
        {
            "int": "an integer",
            "float": "a number",
            "str": "a string",
            "bool": "true or false",
            "list": "a list",
        }[k.__name__]
        for k in kinds
    )


def _dataclass_from(
    cls: type, table: dict[str, Any], where: str, convert: dict[str, Any] | None = None
) -> Any:
    """Build ``cls`` from a table whose keys are its fields (type-checked against defaults)."""
    names = {f.name for f in fields(cls)} - set(convert or {})
    _check(table, names | set(convert or {}), where)
    values = {}
    defaults = cls()
    for key, value in table.items():
        if convert and key in convert:
            values[key] = convert[key](value, f"{where}.{key}")
            continue
        default = getattr(defaults, key)
        if isinstance(default, bool):
            values[key] = _typed(value, bool, f"{where}.{key}")
        elif isinstance(default, float):
            values[key] = float(_typed(value, (int, float), f"{where}.{key}"))
        elif isinstance(default, int):
            values[key] = _typed(value, int, f"{where}.{key}")
        else:
            values[key] = _typed(value, str, f"{where}.{key}")
    return cls(**values)


def _gesture(value: Any, where: str) -> Gesture:
    try:
        return Gesture.from_label(_typed(value, str, where))
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None


def _names(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{where}: expected a list of strings")
    return tuple(value)


def _pair(value: Any, where: str, kind: type = float) -> tuple:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError(f"{where}: expected two numbers")
    return tuple(kind(_typed(v, (int, float) if kind is float else int, where)) for v in value)


def _script(value: Any, where: str) -> tuple[ScriptedGesture, ...]:
    if not isinstance(value, list):
        raise ValueError(f"{where}: expected a list of {{at, gesture}} tables")
    steps = []
    for i, item in enumerate(value):
        at = f"{where}[{i}]"
        _check(item, {"at", "gesture"}, at)
        if "at" not in item or "gesture" not in item:
            raise ValueError(f"{at}: needs 'at' and 'gesture'")
        steps.append(
            ScriptedGesture(
                float(_typed(item["at"], (int, float), f"{at}.at")),
                _gesture(item["gesture"], f"{at}.gesture"),
            )
        )
    return tuple(steps)


def _gesture_labels(value: Any, where: str) -> tuple[str, ...]:
    """A gesture's label or a list of them, each checked to be a gesture."""
    items = value if isinstance(value, list) else [value]
    return tuple(_gesture(g, f"{where}[{i}]").label for i, g in enumerate(items))


def _policy_in_commander(value: Any, where: str) -> Any:
    # One place for the policy: a second one here would be silently overridden.
    raise ValueError(f"{where}: set the command policy with the top-level 'policy' key")


def _vehicle(name: str) -> Vehicle:
    try:
        return Vehicle(name)
    except ValueError:
        expected = " or ".join(repr(v.value) for v in Vehicle)
        raise ValueError(f"vehicle: expected {expected}, got {name!r}") from None


def _without_finish(table: Any, vehicle: Vehicle) -> Any:
    """The mission table less ``finish``, which may only repeat the vehicle's own ending."""
    if not isinstance(table, dict) or "finish" not in table:
        return table
    finish = _typed(table["finish"], str, "mission.finish")
    if finish != _FINISH[vehicle]:
        raise ValueError(
            f"mission.finish: a {vehicle} mission ends with {_FINISH[vehicle]!r} "
            f"(set by the vehicle; the key may be left out), got {finish!r}"
        )
    return {k: v for k, v in table.items() if k != "finish"}


def _scenario(data: dict[str, Any], path: str, require_files: bool = True) -> Scenario:
    _check(data, _TOP, "scenario")
    for key in ("name", "vehicle", "time_limit_s"):
        if key not in data:
            raise ValueError(f"missing key {key!r}")
    vehicle = _vehicle(_typed(data["vehicle"], str, "vehicle"))
    world = World.from_dict(data.get("world", {}), "world")
    operator = _dataclass_from(
        OperatorSpec, data.get("operator", {}), "operator", {"position": _pair, "script": _script}
    )
    if operator.kind not in ("scripted", "reactive"):
        raise ValueError(f"operator.kind: expected 'scripted' or 'reactive', got {operator.kind!r}")
    if operator.kind == "scripted" and not operator.script:
        raise ValueError("operator.script: a scripted operator needs a script")
    if operator.devices not in DEVICE_SETS:
        raise ValueError(
            f"operator.devices: expected one of {', '.join(DEVICE_SETS)}, got {operator.devices!r}"
        )
    checks.check_operator(operator)
    table = data.get("recognizer", {})
    recognizer = _dataclass_from(
        RecognizerSpec,
        # The default kind is checked like a written one (the bundled checkpoint is there).
        {"kind": "model", **table} if isinstance(table, dict) else table,
        "recognizer",
        {
            "agreement": lambda v, w: _pair(v, w, int),
            "kind": lambda v, w: checks.recognizer_choice(_typed(v, str, w), require_files),
        },
    )
    if recognizer.rule not in RULES:
        raise ValueError(
            f"recognizer.rule: expected one of {', '.join(RULES)}, got {recognizer.rule!r}"
        )
    checks.check_recognizer(recognizer)
    mission = _dataclass_from(
        MissionSpec,
        _without_finish(data.get("mission", {}), vehicle),
        "mission",
        {
            "waypoints": _names,
            "photo_targets": _names,
            "emergency": _gesture_labels,
            "land_on": lambda v, w: _typed(v, str, w),
        },
    )
    checks.check_numbers("mission", mission)
    goal_names = {g.name for g in world.goals}
    for key in ("waypoints", "photo_targets"):
        missing = [n for n in getattr(mission, key) if n not in goal_names]
        if missing:
            raise ValueError(
                f"mission.{key}: {missing} are not goals of the world (goals: {sorted(goal_names)})"
            )
    if mission.land_on and mission.land_on not in {p.name for p in world.landing_pads}:
        raise ValueError(f"mission.land_on: no landing pad named {mission.land_on!r}")
    success_table = data.get("success", {})
    if isinstance(success_table, dict) and "require_all_goals" in success_table:
        raise ValueError(
            "success.require_all_goals: no longer a setting (it had no effect): a mission "
            "succeeds only with every goal done; remove the key"
        )
    success = _dataclass_from(SuccessSpec, success_table, "success")
    checks.check_numbers("success", success)
    policy = _typed(data.get("policy", "momentary"), str, "policy")
    try:
        policy_value = Policy(policy)
    except ValueError:
        raise ValueError(f"policy: expected 'momentary' or 'latched', got {policy!r}") from None
    commander = _dataclass_from(
        CommanderSettings,
        data.get("commander", {}),
        "commander",
        {
            "policy": _policy_in_commander,
            "vocabulary": _gesture_labels,
        },
    )
    commander = dataclasses.replace(commander, policy=policy_value)
    checks.check_commander(commander)
    checks.check_watchdog(commander, recognizer)
    heard = commander.vocabulary
    unheard = [g for g in mission.emergency if heard and g not in heard]
    if unheard:
        raise ValueError(
            f"mission.emergency: {', '.join(unheard)} not in commander.vocabulary, which the "
            "commander would reject"
        )
    start = StartPose.from_dict(data.get("start", {}), "start")
    checks.check_places(
        world,
        start,
        operator,
        {"vehicle": vehicle, "mission": mission, "success": success, "commander": commander},
    )
    time_limit = float(_typed(data["time_limit_s"], (int, float), "time_limit_s"))
    checks.check_time_limit(time_limit)
    seed = _typed(data.get("seed", 0), int, "seed")
    if seed < 0:
        raise ValueError(f"seed: must be at least 0, got {seed}")
    faults = data.get("faults", [])
    if not isinstance(faults, list) or not all(isinstance(f, dict) for f in faults):
        raise ValueError("faults: expected [[faults]] tables")
    return Scenario(
        name=_typed(data["name"], str, "name"),
        vehicle=vehicle,
        time_limit_s=time_limit,
        world=world,
        start=start,
        operator=operator,
        recognizer=recognizer,
        mission=mission,
        success=success,
        commander=commander,
        description=_typed(data.get("description", ""), str, "description"),
        seed=seed,
        faults=FaultSet.from_tables(faults, ""),
        path=path,
    )
