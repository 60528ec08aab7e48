"""Which recogniser a mission runs with: a ``RecognizerChoice``, parsed once from its string.

``model[:CKPT]`` (a checkpoint, the bundled one by default; a ``.onnx`` file written by
``simgesture export`` runs through onnxruntime), ``oracle``, ``accuracy:P``
(uniform confusion at accuracy P), ``confusion:FILE`` (a confusion matrix as ``simgesture
train`` writes it) or ``swap:A>B[@P]`` (gesture A read as B with probability P, 1 by default;
everything else read correctly). ``RecognizerChoice.parse`` checks a string without building
anything, so a sweep can reject a bad condition before its first run; ``str`` of the choice
spells it one way. ``decision_settings`` gives the decision rule the recogniser runs under.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from simgesture.paths import asset_path
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.recognition.deploy.engines import DEFAULT_ENGINE
from simgesture.vocabulary import GESTURES, Gesture, vocabulary_order

if TYPE_CHECKING:
    from simgesture.streams.live import SyntheticSource

BUNDLED_CHECKPOINT = ("recognizer", "compact_llr.pt")
KINDS = "model[:CKPT], oracle, accuracy:P, confusion:FILE or swap:A>B[@P]"


class RecognizerKind(enum.StrEnum):
    MODEL = "model"
    ORACLE = "oracle"
    ACCURACY = "accuracy"
    CONFUSION = "confusion"
    SWAP = "swap"


def _probability(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} needs a number, got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{what} must be within [0, 1], got {value}")
    return value


@dataclass(frozen=True)
class RecognizerChoice:
    """A recogniser, parsed: what ``make_backend`` builds and what a study's condition and a
    scenario's ``recognizer.kind`` hold. ``str`` gives its one spelling: gesture labels as in
    the vocabulary, probabilities as numbers, files as absolute paths (so that every worker,
    wherever it runs, finds them), and ``model`` for the bundled checkpoint."""

    kind: RecognizerKind
    path: Path | None = None  # the checkpoint or confusion matrix named (absolute); None: bundled
    probability: float = 1.0  # accuracy:P, or the swap probability
    swap: tuple[Gesture, Gesture] | None = None

    def __post_init__(self) -> None:
        """A value made directly, not parsed, must still be one a string can spell."""
        object.__setattr__(self, "kind", RecognizerKind(self.kind))
        if self.kind == RecognizerKind.CONFUSION and self.path is None:
            raise ValueError("a confusion recogniser needs its matrix's path")
        if self.kind == RecognizerKind.SWAP and self.swap is None:
            raise ValueError("a swap recogniser needs its (source, target) gestures")
        if not 0.0 <= self.probability <= 1.0:
            raise ValueError(f"probability must be within [0, 1], got {self.probability}")

    @classmethod
    def parse(cls, text: str, require_files: bool = True) -> RecognizerChoice:
        """The recogniser a string names; ``ValueError`` (or ``FileNotFoundError`` for a
        missing file) saying what is wrong otherwise. ``require_files=False`` skips the
        checks that files exist (a string read back from a study's results, whose checkpoint
        may be gone)."""
        name, _, argument = text.strip().partition(":")
        if name == RecognizerKind.MODEL:
            if text.strip() != "model" and not argument.strip():
                raise ValueError(
                    f"recognizer {text!r}: no checkpoint after 'model:' (give "
                    "model:PATH, or model for the bundled one)"
                )
            choice = cls(RecognizerKind.MODEL, Path(argument).resolve() if argument else None)
            if require_files and not choice.file.is_file():
                shown = Path(argument) if argument else choice.file
                raise FileNotFoundError(f"recognizer {text!r}: checkpoint not found: {shown}")
            return choice
        if name == RecognizerKind.ORACLE and not argument:
            return cls(RecognizerKind.ORACLE)
        if name == RecognizerKind.ACCURACY:
            return cls(RecognizerKind.ACCURACY, probability=_probability(argument, "accuracy:P"))
        if name == RecognizerKind.CONFUSION:
            if not argument.strip():
                raise ValueError(f"recognizer {text!r}: no file after 'confusion:'")
            path = Path(argument)
            if require_files and not path.is_file():
                raise FileNotFoundError(f"recognizer {text!r}: confusion matrix not found: {path}")
            return cls(RecognizerKind.CONFUSION, path.resolve())
        if name == RecognizerKind.SWAP:
            pair, _, probability = argument.partition("@")
            source, arrow, target = pair.partition(">")
            if not arrow:
                raise ValueError(
                    f"recognizer {text!r}: expected swap:A>B[@P], e.g. swap:Release Brake>Brake@0.5"
                )
            a, b = Gesture.from_label(source), Gesture.from_label(target)
            if Gesture.NULL in (a, b) or a is b:
                raise ValueError(f"recognizer {text!r}: a swap needs two different gestures")
            p = _probability(probability, "swap:A>B@P") if probability else 1.0
            return cls(RecognizerKind.SWAP, probability=p, swap=(a, b))
        raise ValueError(f"unknown recognizer {text!r}: expected {KINDS}")

    @property
    def file(self) -> Path | None:
        """The file the backend reads: the checkpoint (the bundled one for plain ``model``)
        or the confusion matrix; None for the other kinds."""
        if self.kind == RecognizerKind.MODEL and self.path is None:
            return asset_path(*BUNDLED_CHECKPOINT)
        return self.path

    def __str__(self) -> str:
        if self.kind in (RecognizerKind.MODEL, RecognizerKind.CONFUSION):
            return str(self.kind) if self.path is None else f"{self.kind}:{self.path}"
        if self.kind == RecognizerKind.ORACLE:
            return "oracle"
        if self.kind == RecognizerKind.ACCURACY:
            return f"accuracy:{self.probability:g}"
        source, target = self.swap
        return f"swap:{source.label}>{target.label}@{self.probability:g}"


BUNDLED_MODEL = RecognizerChoice(RecognizerKind.MODEL)  # plain ``model``


@lru_cache(maxsize=8)
def load_recognizer(path: Path, engine: str = DEFAULT_ENGINE):
    """A checkpoint (or an exported ``.onnx`` model), loaded once per process (a worker
    running many missions shares it) to run on ``engine`` (``recognition.deploy.inference``:
    onnxruntime, or torch), and checked to fit the missions (``check_fits``)."""
    from simgesture.recognition.deploy.inference import load_for_inference

    recognizer = load_for_inference(path, engine)
    check_fits(recognizer, path)
    return recognizer


def mission_streams() -> dict[str, tuple[int, float]]:
    """The streams a mission's wearables may deliver, whichever set the operator wears:
    stream id -> (channels, rate in Hz)."""
    from simgesture.streams.devices import device_set
    from simgesture.streams.types import DEVICE_SETS

    return {
        device.stream_id(modality): (len(columns), device.rate_hz)
        for name in DEVICE_SETS
        for device in device_set(name)
        for modality, columns in device.modalities.items()
    }


def fit_problems(recognizer) -> list[str]:
    """What keeps a recogniser from deciding a mission: classes other than the vocabulary's
    gestures (matched by name, in any order), streams the mission's devices do not deliver or
    deliver at another rate or width, windows whose length does not match their rate."""
    problems = []
    vocabulary = [g.label for g in GESTURES]
    unknown = [c for c in recognizer.classes if c not in vocabulary]
    missing = [c for c in vocabulary if c not in recognizer.classes]
    twice = sorted({c for c in recognizer.classes if recognizer.classes.count(c) > 1})
    if unknown or missing or twice:
        parts = [
            f"{what} {', '.join(names)}"
            for what, names in (("unknown", unknown), ("lacking", missing), ("twice", twice))
            if names
        ]
        problems.append(
            f"classes are not the vocabulary's {len(vocabulary)} gestures ({'; '.join(parts)})"
        )
    delivered = mission_streams()
    for shape, rate in zip(recognizer.shapes, recognizer.rates_hz, strict=True):
        if shape.stream_id not in delivered:
            problems.append(
                f"stream {shape.stream_id} is not one the mission's devices deliver "
                f"({', '.join(delivered)})"
            )
            continue
        channels, mission_rate = delivered[shape.stream_id]
        if shape.channels != channels:
            problems.append(
                f"stream {shape.stream_id} has {shape.channels} channels, the mission's {channels}"
            )
        if rate != mission_rate:
            problems.append(
                f"stream {shape.stream_id} at {rate:g} Hz, the mission's at {mission_rate:g} Hz"
            )
        expected = recognizer.window.samples(rate)
        if shape.length != expected:
            problems.append(
                f"stream {shape.stream_id}: a {recognizer.window.length_s:g} s window at "
                f"{rate:g} Hz is {expected} samples, the model's is {shape.length}"
            )
    return problems


def check_fits(recognizer, path: Path) -> None:
    """Refuse, in one line naming what differs, a recogniser that cannot decide a mission."""
    from simgesture.recognition.model.checkpoint import CheckpointError

    problems = fit_problems(recognizer)
    if problems:
        raise CheckpointError(f"{path}: does not fit the missions: {'; '.join(problems)}")


def swap_matrix(source: Gesture, target: Gesture, probability: float) -> np.ndarray:
    """The identity, except that ``source`` is read as ``target`` with ``probability``."""
    matrix = np.eye(len(GESTURES))
    matrix[source, source] = 1.0 - probability
    matrix[source, target] = probability
    return matrix


def make_backend(
    choice: RecognizerChoice,
    intended,
    delay_s: float,
    rng: np.random.Generator,
    engine: str = DEFAULT_ENGINE,
):
    """The recogniser backend ``choice`` names (see the module docstring), a model running on
    ``engine``; a string must be parsed first (``RecognizerChoice.parse``)."""
    # Here, not at the top: checking a string (a scenario being loaded) needs no torch.
    from simgesture.recognition.decisions.online import (
        ConfusionBackend,
        ModelBackend,
        OracleBackend,
    )

    if not isinstance(choice, RecognizerChoice):
        raise TypeError(
            f"make_backend needs a RecognizerChoice (RecognizerChoice.parse), got {choice!r}"
        )
    if choice.kind == RecognizerKind.MODEL:
        return ModelBackend(load_recognizer(choice.file, engine))
    if choice.kind == RecognizerKind.ORACLE:
        return OracleBackend(intended, delay_s)
    if choice.kind == RecognizerKind.ACCURACY:
        return ConfusionBackend.uniform(intended, choice.probability, rng, delay_s)
    if choice.kind == RecognizerKind.CONFUSION:
        return ConfusionBackend.from_csv(choice.file, intended, rng, delay_s)
    return ConfusionBackend(intended, swap_matrix(*choice.swap, choice.probability), rng, delay_s)


def decision_settings(spec: RecognizerSpec, backend, rule: str | None = None) -> DecisionSettings:
    """The scenario's decision rule (``rule`` overrides its choice) and thresholds. A negative
    ``min_margin`` asks for the model's own (``operating_points.loop_settings``): its
    operating points for the rule when the checkpoint has them (per-class margins chosen for
    the loop, used as they are); for the agreement rule without them, its margins calibrated
    against Null, per class or one for all, with the rule's default margin as the floor (and
    the margin for every class without calibration)."""
    from simgesture.recognition.decisions.online import ModelBackend
    from simgesture.recognition.decisions.operating_points import loop_settings
    from simgesture.recognition.decisions.rules import DecisionSettings

    own = spec.min_margin < 0
    settings = DecisionSettings(
        spec.hop_s,
        spec.min_probability,
        DecisionSettings.min_margin if own else spec.min_margin,
        None,
        spec.agreement,
        spec.refractory_s,
        rule or spec.rule,
        spec.half_life_s,
        spec.evidence_cap,
    )
    if not own or not isinstance(backend, ModelBackend):
        return settings
    classes = backend.recognizer.classes
    chosen = loop_settings(backend.recognizer.info, classes, settings)
    # per class in the recogniser's order; the backend's verdicts come in the vocabulary's
    order = vocabulary_order(classes)
    return replace(
        chosen,
        class_margins=_reordered(chosen.class_margins, order),
        null_margins=_reordered(chosen.null_margins, order),
    )


def _reordered(values: tuple[float, ...] | None, order: list[int]) -> tuple[float, ...] | None:
    return None if values is None else tuple(values[i] for i in order)


class Intended:
    """The gesture the synthetic operator is performing at any time: (gesture, instance) —
    what the oracle-like recognisers read (the score reads the run log's truth instead)."""

    def __init__(self, source: SyntheticSource) -> None:
        self.source = source

    def __call__(self, t: float) -> tuple[Gesture, int] | None:
        for index, segment in enumerate(reversed(self.source.labels)):
            if segment.start <= t < segment.end:
                if segment.label == "Null":
                    return None
                return Gesture.from_label(segment.label), len(self.source.labels) - 1 - index
            if segment.end <= t:
                return None
        return None


@dataclass(frozen=True)
class RecognizerSpec:
    """The recogniser and its decision rule. The rule's defaults are ``DecisionSettings``' own,
    except ``min_margin``'s: by default, the checkpoint's own margins."""

    # model[:CKPT] | oracle | accuracy:P | confusion:FILE | swap:A>B[@P], as the file spells
    # it; parsed (and its files checked) when the scenario is loaded
    kind: RecognizerChoice = BUNDLED_MODEL
    delay_s: float = 1.0  # oracle and confusion backends
    hop_s: float = DecisionSettings.hop_s  # s between two decisions (windows scored)
    min_probability: float = DecisionSettings.min_probability  # agreement rule: least score
    min_margin: float = -1.0  # < 0: the checkpoint's own margins for the rule
    agreement: tuple[int, int] = DecisionSettings.agreement  # agreement rule
    refractory_s: float = DecisionSettings.refractory_s  # s without decisions after one
    rule: str = DecisionSettings.rule  # "agreement" (k of n windows) | "evidence" (accumulated)
    # evidence rule: evidence this old counts half (a calibrated checkpoint brings its own)
    half_life_s: float = DecisionSettings.half_life_s
    evidence_cap: float = DecisionSettings.evidence_cap  # the most one window adds
