"""What a study runs: every (scenario, condition, seed), each one mission."""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, replace
from pathlib import Path

from simgesture.missions.recognizers import RecognizerChoice, RecognizerKind
from simgesture.missions.scenario import load_scenario
from simgesture.recognition.decisions.rules import RULES
from simgesture.recognition.deploy.engines import DEFAULT_ENGINE
from simgesture.streams.faults import NO_FAULTS, FaultSet
from simgesture.vocabulary import Gesture

RECORD_MODES = ("failures", "all", "none")

# The pairs docs/gestures.md calls dangerous or confusable, both directions
# where both can happen in a mission. ``--conditions dangerous`` probes each on its own.
DANGEROUS_SWAPS = (
    (Gesture.ENGINE_START_LEFT, Gesture.CUT_ENGINE_LEFT),
    (Gesture.CUT_ENGINE_LEFT, Gesture.ENGINE_START_LEFT),
    (Gesture.UP, Gesture.DOWN),
    (Gesture.DOWN, Gesture.UP),
    (Gesture.COME_CLOSE, Gesture.MOVE_AWAY),
    (Gesture.MOVE_AWAY, Gesture.COME_CLOSE),
    (Gesture.BRAKE, Gesture.RELEASE_BRAKE),
    (Gesture.RELEASE_BRAKE, Gesture.BRAKE),
    (Gesture.STOP, Gesture.STRAIGHT),
    (Gesture.STRAIGHT, Gesture.STOP),
    (Gesture.LEFT, Gesture.RIGHT),
    (Gesture.RIGHT, Gesture.LEFT),
    (Gesture.TAKE_PHOTO, Gesture.STOP),
    (Gesture.STRAIGHT, Gesture.COME_CLOSE),
    (Gesture.DOWN, Gesture.SLOW_DOWN),
    (Gesture.FOLLOW, Gesture.STOP),
)
DANGEROUS_SWAP_PROBABILITY = 0.5
ENROL = "enrol"  # the condition modifier: model+enrol
FAULTS = "|"  # between a condition's recogniser and its faults: model+evidence|loss:0.3


@dataclass(frozen=True)
class Condition:
    """What a study flies a scenario with: a recogniser and, optionally, the decision rule
    (``model+evidence`` flies the model under the evidence rule; a condition without
    ``+RULE`` leaves the rule to the study or the scenario), and the sensor faults injected
    on top of the scenario's (a study's ``--faults`` axis). ``str`` spells it one way: the
    recogniser's spelling, then ``+enrol``, ``+RULE``, and ``|FAULTS`` when there are any."""

    recognizer: RecognizerChoice
    rule: str | None = None  # agreement | evidence; None: the study's or the scenario's
    enrol: bool = False  # the operator enrols first and the model adapts to them
    faults: FaultSet = NO_FAULTS

    def __post_init__(self) -> None:
        if self.enrol and self.recognizer.kind != RecognizerKind.MODEL:
            raise ValueError(
                f"+{ENROL}: enrolment adapts a model recogniser (model[:CKPT]); "
                f"{self.recognizer} has nothing to adapt"
            )

    @classmethod
    def parse(cls, text: str, require_files: bool = True) -> Condition:
        """The condition a string names (errors as ``RecognizerChoice.parse`` raises them;
        ``require_files=False`` for a condition read back from a study's results):
        ``RECOGNIZER[+enrol][+RULE][|FAULTS]``."""
        text, bar, faults = text.partition(FAULTS)
        fault_set = FaultSet.parse(faults, f"condition {text}{bar}{faults!r}") if bar else NO_FAULTS
        recognizer, rule, enrol = text, None, False
        head, plus, last = recognizer.rpartition("+")
        if plus and last in RULES:
            recognizer, rule = head, last
        head, plus, last = recognizer.rpartition("+")
        if plus and last == ENROL:
            recognizer, enrol = head, True
        return cls(RecognizerChoice.parse(recognizer, require_files), rule, enrol, fault_set)

    def __str__(self) -> str:
        modifiers = [ENROL] * self.enrol + [self.rule] * (self.rule is not None)
        spelt = "+".join([str(self.recognizer), *modifiers])
        return f"{spelt}{FAULTS}{self.faults}" if self.faults else spelt


@dataclass(frozen=True, order=True)
class RunKey:
    scenario: str  # the scenario's name
    condition: str  # the condition as str(Condition) spells it: the row's identity
    seed: int


@dataclass(frozen=True)
class StudySpec:
    scenarios: dict[str, Path]  # name -> scenario file
    conditions: tuple[Condition, ...]
    seeds: tuple[int, ...]
    record: str = "failures"  # which runs keep a recording: failures | all | none
    camera_fps: float = 0.0  # onboard frames in kept recordings
    time_limit_s: float | None = None  # overrides every scenario's (quick sweeps)
    rule: str | None = None  # overrides every scenario's decision rule
    # what runs a model checkpoint: onnxruntime | torch (the same rows either way)
    inference: str = DEFAULT_ENGINE
    # record="failures": fly each run unrecorded and export a failure's recording from its log
    # (False: record every run and delete the successes' recordings, as before)
    export_failures: bool = True

    def runs(self) -> list[RunKey]:
        return [
            RunKey(s, str(c), seed)
            for s in self.scenarios
            for c in self.conditions
            for seed in self.seeds
        ]


def swap_condition(source: Gesture, target: Gesture, probability: float) -> Condition:
    swap = RecognizerChoice(RecognizerKind.SWAP, probability=probability, swap=(source, target))
    return Condition(swap)


def parse_conditions(text: str) -> tuple[Condition, ...]:
    """Comma-separated recogniser strings, each checked and optionally followed by
    ``+agreement`` or ``+evidence`` (the decision rule it flies under); ``dangerous`` expands
    to a swap probe of every dangerous pair. Two that spell the same condition are an error."""
    conditions: list[Condition] = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        if item == "dangerous":
            conditions += [
                swap_condition(a, b, DANGEROUS_SWAP_PROBABILITY) for a, b in DANGEROUS_SWAPS
            ]
            continue
        conditions.append(Condition.parse(item))
    if not conditions:
        raise ValueError("--conditions: give at least one condition")
    _refuse_twice("--conditions", conditions, text)
    return tuple(conditions)


def _refuse_twice(option: str, items: list, text: str) -> None:
    """An axis that names one item twice (as spelt once parsed) is an error."""
    spelt = [str(item) for item in items]
    twice = sorted({s for s in spelt if spelt.count(s) > 1})
    if twice:
        raise ValueError(f"{option}: {', '.join(twice)} given twice in {text!r}")


def parse_fault_axis(text: str) -> tuple[FaultSet, ...]:
    """A study's ``--faults``: comma-separated fault sets (``none``, ``drop:watch_left@30``,
    ``loss:0.3``, several joined by ``&``), each parsed once here. Two that spell the same
    set are an error."""
    sets = [FaultSet.parse(part, "--faults") for part in text.split(",") if part.strip()]
    if not sets:
        raise ValueError("--faults: give at least one fault set (none for no fault)")
    _refuse_twice("--faults", sets, text)
    return tuple(sets)


def with_faults(
    conditions: tuple[Condition, ...], faults: tuple[FaultSet, ...]
) -> tuple[Condition, ...]:
    """Every condition under every fault set (the conditions' own faults kept first)."""
    return tuple(replace(c, faults=c.faults + f) for c in conditions for f in faults)


def scenario_files(paths: list[str | Path]) -> dict[str, Path]:
    """Scenario name -> file, each file loaded (so validated) once here."""
    files: dict[str, Path] = {}
    for path in (Path(p).resolve() for p in paths):
        name = load_scenario(path).name
        if name in files and files[name] != path:
            raise ValueError(f"two scenario files are named {name!r}: {files[name]} and {path}")
        files[name] = path
    if not files:
        raise ValueError("--scenarios: give at least one scenario file")
    return files


def slug(text: str) -> str:
    """A file-name-safe form of a condition that no other condition shares
    (``swap:Up>Down@0.5`` → ``swap-Up-Down-0.5-<hash>``)."""
    readable = re.sub(r"[^A-Za-z0-9.]+", "-", text).strip("-")[-60:]
    return f"{readable}-{hashlib.sha1(text.encode()).hexdigest()[:6]}"
