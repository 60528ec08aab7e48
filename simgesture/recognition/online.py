"""Online recognition: sensor chunks in, a decision every hop.

A backend gives a ``WindowVerdict`` for the window ending now — class scores and, for the model,
the per-modality LLRs and attention weights behind them. A decision rule turns verdicts into
decisions (``DecisionSettings.rule``): ``AgreementRule`` (k of the last n windows agree on a
class that passes the thresholds, ``simgesture.recognition.decision``) or ``EvidenceRule``
(the windows' evidence accumulated with a leak, ``simgesture.recognition.evidence``). Backends:
``ModelBackend`` (a checkpoint on the sensor streams), ``OracleBackend`` (the intended gesture
after a delay) and ``ConfusionBackend`` (the intended gesture replaced by a confusion model,
the error held for the whole gesture instance, as a real recogniser's errors persist across
consecutive windows).
"""

from __future__ import annotations

import csv
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from simgesture.recognition.checkpoint import Recognizer
from simgesture.recognition.decision import (
    AgreementRule,
    Decision,
    DecisionSettings,
    WindowVerdict,
    softmax,
    with_null_column,
)
from simgesture.recognition.evidence import EvidenceRule
from simgesture.streams.types import StreamChunk
from simgesture.vocabulary import GESTURES, Gesture, vocabulary_order

if TYPE_CHECKING:
    from simgesture.recognition.deployed import OnnxRecognizer

IntendedGesture = Callable[[float], tuple[Gesture, int] | None]  # (gesture, instance id) at t


def _one_hot(index: int | None, classes: int, confidence: float = 8.0) -> np.ndarray:
    scores = np.zeros(classes)
    if index is not None:
        scores[index] = confidence
    return scores


def _verdict(
    t: float, scores: np.ndarray, llr=None, attention=None, null: float | None = None
) -> WindowVerdict:
    return WindowVerdict(t, scores, softmax(with_null_column(scores, null)), llr, attention, null)


class OracleBackend:
    """The intended gesture, recognised ``delay_s`` after its onset, for as long as it lasts."""

    def __init__(self, intended: IntendedGesture, delay_s: float = 1.0) -> None:
        self.intended, self.delay_s = intended, delay_s

    def ingest(self, chunks: list[StreamChunk]) -> None:
        """The oracle needs no sensor data."""

    def verdict(self, t: float) -> WindowVerdict:
        now = self.intended(t - self.delay_s)
        index = None if now is None or now[0] is Gesture.NULL else int(now[0])
        return _verdict(t, _one_hot(index, len(GESTURES)))


class ConfusionBackend:
    """The intended gesture read through a confusion model: row i of ``matrix`` gives the
    probabilities of reading gesture i as each class. One draw per gesture instance, so an
    error lasts as long as the gesture does."""

    def __init__(
        self,
        intended: IntendedGesture,
        matrix: np.ndarray,
        rng: np.random.Generator,
        delay_s: float = 1.0,
    ) -> None:
        matrix = np.asarray(matrix, dtype=float)
        n = len(GESTURES)
        if (
            matrix.shape != (n, n)
            or not np.isfinite(matrix).all()
            or np.any(matrix < 0)
            or np.any(matrix.sum(axis=1) <= 0)
        ):
            raise ValueError(
                f"confusion matrix must be {n}x{n} finite, non-negative rows with mass"
            )
        self.matrix = matrix / matrix.sum(axis=1, keepdims=True)
        self.intended, self.rng, self.delay_s = intended, rng, delay_s
        self._drawn: dict[int, int] = {}

    @classmethod
    def uniform(
        cls,
        intended: IntendedGesture,
        accuracy: float,
        rng: np.random.Generator,
        delay_s: float = 1.0,
    ) -> ConfusionBackend:
        if not 0.0 <= accuracy <= 1.0:
            raise ValueError(f"accuracy must be within [0, 1], got {accuracy}")
        n = len(GESTURES)
        matrix = np.full((n, n), (1.0 - accuracy) / (n - 1))
        np.fill_diagonal(matrix, accuracy)
        return cls(intended, matrix, rng, delay_s)

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        intended: IntendedGesture,
        rng: np.random.Generator,
        delay_s: float = 1.0,
    ) -> ConfusionBackend:
        """A confusion matrix as ``simgesture train`` writes it (counts; rows = true class)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"confusion matrix not found: {path}")
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
        names = [g.label for g in GESTURES]
        if (
            not rows
            or rows[0][1:] != names
            or [r[0] for r in rows[1:]] != names
            or any(len(r) != len(names) + 1 for r in rows[1:])
        ):
            raise ValueError(
                f"{path}: expected a 20-class confusion matrix with the "
                "vocabulary's class names as header and first column"
            )
        counts = np.array(
            [
                [_count(v, f"{path}:{i + 2}: column {names[j]!r}") for j, v in enumerate(r[1:])]
                for i, r in enumerate(rows[1:])
            ]
        )
        empty = [names[i] for i in np.flatnonzero(counts.sum(axis=1) == 0)]
        if empty:
            raise ValueError(
                f"{path}: the rows of {', '.join(empty)} hold no counts: the matrix says nothing "
                "of how those gestures are read (a matrix of zeros is not the identity)"
            )
        return cls(intended, counts, rng, delay_s)

    def ingest(self, chunks: list[StreamChunk]) -> None:
        """The confusion model needs no sensor data."""

    def verdict(self, t: float) -> WindowVerdict:
        now = self.intended(t - self.delay_s)
        if now is None or now[0] is Gesture.NULL:
            return _verdict(t, _one_hot(None, len(GESTURES)))
        gesture, instance = now
        if instance not in self._drawn:
            self._drawn[instance] = int(self.rng.choice(len(GESTURES), p=self.matrix[gesture]))
        return _verdict(t, _one_hot(self._drawn[instance], len(GESTURES)))


def _count(cell: str, where: str) -> float:
    """One cell of a confusion matrix: a finite, non-negative count."""
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(f"{where}: {cell!r} is not a number") from None
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{where}: {cell!r} is not a finite, non-negative count")
    return value


class ModelBackend:
    """A trained recogniser on the latest window of every stream: a checkpoint, or a graph
    exported from one and run by onnxruntime."""

    def __init__(self, recognizer: Recognizer | OnnxRecognizer) -> None:
        self.recognizer = recognizer
        # the verdicts' classes in the vocabulary's order, whatever order the model's are in
        self._order = np.array(vocabulary_order(list(recognizer.classes)))
        self._lengths = {s.stream_id: s.length for s in recognizer.shapes}
        self._buffers: dict[str, deque[np.ndarray]] = {s: deque() for s in self._lengths}
        self._counts = dict.fromkeys(self._lengths, 0)

    def ingest(self, chunks: list[StreamChunk]) -> None:
        for chunk in chunks:
            if chunk.stream_id not in self._buffers:
                continue
            buffer = self._buffers[chunk.stream_id]
            buffer.append(chunk.values)
            self._counts[chunk.stream_id] += len(chunk.values)
            need = self._lengths[chunk.stream_id]
            while self._counts[chunk.stream_id] - len(buffer[0]) >= need:
                self._counts[chunk.stream_id] -= len(buffer.popleft())

    def verdict(self, t: float) -> WindowVerdict | None:
        windows = {}
        for stream_id, need in self._lengths.items():
            if self._counts[stream_id] < need:
                return None  # not a full window yet
            windows[stream_id] = np.concatenate(self._buffers[stream_id])[-need:][None]
        out = self.recognizer.classify(windows)
        return _verdict(
            t,
            out.scores[0].numpy().astype(float)[self._order],
            None if out.llr is None else out.llr[0].numpy()[:, self._order],
            None if out.attention is None else out.attention[0].numpy(),
            None if out.null is None else float(out.null[0]),
        )


def decision_rule(settings: DecisionSettings) -> AgreementRule | EvidenceRule:
    """The rule ``settings.rule`` names, with ``settings``."""
    return EvidenceRule(settings) if settings.rule == "evidence" else AgreementRule(settings)


class OnlineRecognizer:
    """A backend and a decision rule, run every hop."""

    def __init__(
        self,
        backend: OracleBackend | ConfusionBackend | ModelBackend,
        settings: DecisionSettings = DecisionSettings(),
    ) -> None:
        self.backend = backend
        self.settings = settings
        self.rule = decision_rule(settings)
        self.hop_s = settings.hop_s

    def update(self, t: float, chunks: list[StreamChunk]) -> Decision:
        self.backend.ingest(chunks)
        return self.rule.decide(self.backend.verdict(t), t)
