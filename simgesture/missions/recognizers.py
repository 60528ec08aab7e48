"""Which recogniser a mission runs with, from one string.

``model[:CKPT]`` (a checkpoint, the bundled one by default; a ``.onnx`` file written by
``simgesture export`` runs through onnxruntime), ``oracle``, ``accuracy:P``
(uniform confusion at accuracy P), ``confusion:FILE`` (a confusion matrix as ``simgesture
train`` writes it) or ``swap:A>B[@P]`` (gesture A read as B with probability P, 1 by default;
everything else read correctly). ``parse_recognizer`` checks a string without building
anything, so a sweep can reject a bad condition before its first run. ``decision_settings``
gives the decision rule the recogniser runs under.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from simgesture.paths import asset_path
from simgesture.vocabulary import GESTURES, Gesture

if TYPE_CHECKING:
    from simgesture.missions.scenario import RecognizerSpec
    from simgesture.recognition.decision import DecisionSettings
    from simgesture.streams.live import SyntheticSource

BUNDLED_CHECKPOINT = ("recognizer", "compact_llr.pt")
KINDS = "model[:CKPT], oracle, accuracy:P, confusion:FILE or swap:A>B[@P]"


@dataclass(frozen=True)
class RecognizerChoice:
    name: str  # model | oracle | accuracy | confusion | swap
    path: Path | None = None  # model checkpoint or confusion matrix
    probability: float = 1.0  # accuracy:P, or the swap probability
    swap: tuple[Gesture, Gesture] | None = None


def _probability(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} needs a number, got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{what} must be within [0, 1], got {value}")
    return value


def parse_recognizer(kind: str) -> RecognizerChoice:
    """The recogniser a string names; ``ValueError`` (or ``FileNotFoundError`` for a missing
    file) saying what is wrong otherwise."""
    name, _, argument = kind.strip().partition(":")
    if name == "model":
        if kind.strip() != "model" and not argument.strip():
            raise ValueError(
                f"recognizer {kind!r}: no checkpoint after 'model:' (give "
                "model:PATH, or model for the bundled one)"
            )
        path = Path(argument) if argument else asset_path(*BUNDLED_CHECKPOINT)
        if not path.is_file():
            raise FileNotFoundError(f"recognizer {kind!r}: checkpoint not found: {path}")
        return RecognizerChoice("model", path)
    if name == "oracle" and not argument:
        return RecognizerChoice("oracle")
    if name == "accuracy":
        return RecognizerChoice("accuracy", probability=_probability(argument, "accuracy:P"))
    if name == "confusion":
        if not argument.strip():
            raise ValueError(f"recognizer {kind!r}: no file after 'confusion:'")
        path = Path(argument)
        if not path.is_file():
            raise FileNotFoundError(f"recognizer {kind!r}: confusion matrix not found: {path}")
        return RecognizerChoice("confusion", path)
    if name == "swap":
        pair, _, probability = argument.partition("@")
        source, arrow, target = pair.partition(">")
        if not arrow:
            raise ValueError(
                f"recognizer {kind!r}: expected swap:A>B[@P], e.g. swap:Release Brake>Brake@0.5"
            )
        a, b = Gesture.from_label(source), Gesture.from_label(target)
        if Gesture.NULL in (a, b) or a is b:
            raise ValueError(f"recognizer {kind!r}: a swap needs two different gestures")
        p = _probability(probability, "swap:A>B@P") if probability else 1.0
        return RecognizerChoice("swap", probability=p, swap=(a, b))
    raise ValueError(f"unknown recognizer {kind!r}: expected {KINDS}")


def canonical_recognizer(kind: str) -> str:
    """One spelling per recogniser: gesture labels as in the vocabulary, probabilities as
    numbers, files as absolute paths (so that every worker, wherever it runs, finds them)."""
    choice = parse_recognizer(kind)
    if choice.name == "model":
        return "model" if kind.strip() == "model" else f"model:{choice.path.resolve()}"
    if choice.name == "oracle":
        return "oracle"
    if choice.name == "accuracy":
        return f"accuracy:{choice.probability:g}"
    if choice.name == "confusion":
        return f"confusion:{choice.path.resolve()}"
    source, target = choice.swap
    return f"swap:{source.label}>{target.label}@{choice.probability:g}"


@lru_cache(maxsize=8)
def load_recognizer(path: Path):
    """A checkpoint (or an exported ``.onnx`` model), loaded once per process: a worker
    running many missions shares it."""
    if path.suffix == ".onnx":
        from simgesture.recognition.deployed import OnnxRecognizer

        return OnnxRecognizer.load(path)
    from simgesture.recognition.checkpoint import Recognizer

    return Recognizer.load(path)


def swap_matrix(source: Gesture, target: Gesture, probability: float) -> np.ndarray:
    """The identity, except that ``source`` is read as ``target`` with ``probability``."""
    matrix = np.eye(len(GESTURES))
    matrix[source, source] = 1.0 - probability
    matrix[source, target] = probability
    return matrix


def make_backend(kind: str, intended, delay_s: float, rng: np.random.Generator):
    """The recogniser backend ``kind`` names (see the module docstring)."""
    # Here, not at the top: checking a string (a scenario being loaded) needs no torch.
    from simgesture.recognition.online import ConfusionBackend, ModelBackend, OracleBackend

    choice = parse_recognizer(kind)
    if choice.name == "model":
        return ModelBackend(load_recognizer(choice.path))
    if choice.name == "oracle":
        return OracleBackend(intended, delay_s)
    if choice.name == "accuracy":
        return ConfusionBackend.uniform(intended, choice.probability, rng, delay_s)
    if choice.name == "confusion":
        return ConfusionBackend.from_csv(choice.path, intended, rng, delay_s)
    return ConfusionBackend(intended, swap_matrix(*choice.swap, choice.probability), rng, delay_s)


def decision_settings(spec: RecognizerSpec, backend, rule: str | None = None) -> DecisionSettings:
    """The scenario's decision rule (``rule`` overrides its choice) and thresholds. A negative
    ``min_margin`` asks for the model's own (``operating_points.loop_settings``): its
    operating points for the rule when the checkpoint has them (per-class margins chosen for
    the loop, used as they are); for the agreement rule without them, its margins calibrated
    against Null, per class or one for all, with the rule's default margin as the floor (and
    the margin for every class without calibration)."""
    from simgesture.recognition.decision import DecisionSettings
    from simgesture.recognition.online import ModelBackend
    from simgesture.recognition.operating_points import loop_settings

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
    return loop_settings(backend.recognizer.info, backend.recognizer.classes, settings)


class Intended:
    """The gesture the synthetic operator is performing at any time: (gesture, instance) —
    what the oracle-like recognisers read, and the truth a decision is scored against."""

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
