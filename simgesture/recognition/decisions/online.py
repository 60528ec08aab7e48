"""Online recognition: sensor chunks in, a decision every hop.

A backend gives a ``WindowVerdict`` for the window ending now — class scores and, for the model,
the per-modality LLRs and attention weights behind them. A decision rule turns verdicts into
decisions (``DecisionSettings.rule``): ``AgreementRule`` (k of the last n windows agree on a
class that passes the thresholds, ``decisions.rules``) or ``EvidenceRule`` (the windows'
evidence accumulated with a leak, ``decisions.evidence``). Backends:
``ModelBackend`` (a checkpoint on the sensor streams), ``OracleBackend`` (the intended gesture
after a delay) and ``ConfusionBackend`` (the intended gesture replaced by a confusion model,
the error held for the whole gesture instance, as a real recogniser's errors persist across
consecutive windows).
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from simgesture.recognition.decisions.evidence import EvidenceRule
from simgesture.recognition.decisions.instances import Instances, shown_class
from simgesture.recognition.decisions.liveness import (
    STALE_AFTER_S,
    Liveness,
    Sensing,
    StreamChange,
    StreamLiveness,
)
from simgesture.recognition.decisions.rules import (
    AgreementRule,
    Decision,
    DecisionSettings,
    WindowVerdict,
    softmax,
    with_null_column,
)
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.device_subsets import devices_of, is_usable
from simgesture.streams.types import StreamChunk
from simgesture.vocabulary import GESTURES, Gesture, vocabulary_order

if TYPE_CHECKING:
    from simgesture.recognition.deploy.runtime import OnnxRecognizer

IntendedGesture = Callable[[float], tuple[Gesture, int] | None]  # (gesture, instance id) at t


def _one_hot(index: int | None, classes: int, confidence: float = 8.0) -> np.ndarray:
    scores = np.zeros(classes)
    if index is not None:
        scores[index] = confidence
    return scores


def _verdict(
    t: float,
    scores: np.ndarray,
    llr=None,
    attention=None,
    null: float | None = None,
    streams: tuple[str, ...] = (),
) -> WindowVerdict:
    probabilities = softmax(with_null_column(scores, null))
    return WindowVerdict(t, scores, probabilities, llr, attention, null, streams)


class SensorlessBackend:
    """A backend that reads the operator's intent, not the streams: it decides whenever any
    stream is live (so losing every sensor still stops it), from no window of its own."""

    window_s = 0.0

    def ingest(self, chunks: list[StreamChunk]) -> None:
        """It needs no sensor data."""

    def forget(self, stream_id: str) -> None:
        """It holds no window."""

    def ready(self, live: tuple[str, ...]) -> tuple[str, ...]:
        return live

    def usable(self, devices: tuple[str, ...]) -> tuple[bool, str]:
        return bool(devices), "" if devices else "no sensor stream is live"


class OracleBackend(SensorlessBackend):
    """The intended gesture, recognised ``delay_s`` after its onset, for as long as it lasts."""

    def __init__(self, intended: IntendedGesture, delay_s: float = 1.0) -> None:
        self.intended, self.delay_s = intended, delay_s

    def verdict(self, t: float, streams: tuple[str, ...] | None = None) -> WindowVerdict:
        now = self.intended(t - self.delay_s)
        index = None if now is None or now[0] is Gesture.NULL else int(now[0])
        return _verdict(t, _one_hot(index, len(GESTURES)))


class ConfusionBackend(SensorlessBackend):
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

    def verdict(self, t: float, streams: tuple[str, ...] | None = None) -> WindowVerdict:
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


class StreamBuffer:
    """The latest window of one stream on its own sample grid. A gap in its samples (packets
    lost) up to ``STALE_AFTER_S`` is filled by linear interpolation (the recorded-format
    reader fills only gaps up to its ``max_gap_s``, 0.25 s by default: docs/faults.md); a
    longer one starts the window afresh, as does ``clear``. Samples stamped earlier than
    expected (a clock stepped back) are taken as following on."""

    def __init__(self, length: int, rate_hz: float) -> None:
        self.length, self.rate_hz = length, rate_hz
        self.values: np.ndarray | None = None
        self._next: float | None = None  # the stamp the next sample should have

    def clear(self) -> None:
        self.values, self._next = None, None

    @property
    def full(self) -> bool:
        return self.values is not None and len(self.values) >= self.length

    def add(self, chunk: StreamChunk) -> None:
        values = np.asarray(chunk.values, dtype=float)
        if not len(values):
            return
        missing = 0 if self._next is None else round((chunk.start - self._next) * self.rate_hz)
        if missing * (1.0 / self.rate_hz) > STALE_AFTER_S:
            self.clear()
        elif missing > 0 and self.values is not None:
            # the samples in between, on the line from the last one held to the first new one
            steps = np.arange(1, missing + 1)[:, None] / (missing + 1)
            values = np.concatenate(
                [self.values[-1] + steps * (values[0] - self.values[-1]), values]
            )
        joined = values if self.values is None else np.concatenate([self.values, values])
        self.values = joined[-self.length :]
        self._next = chunk.end if missing >= 0 else self._next + len(chunk.values) / self.rate_hz


class ModelBackend:
    """A trained recogniser on the latest window of each live stream: a checkpoint, or a
    graph exported from one and run by onnxruntime. A stream that is not given (not live,
    or without a full window since it came back) is absent to the model (its ``present``
    slot 0), never a frozen window."""

    def __init__(self, recognizer: Recognizer | OnnxRecognizer) -> None:
        self.recognizer = recognizer
        # the verdicts' classes in the vocabulary's order, whatever order the model's are in
        self._order = np.array(vocabulary_order(list(recognizer.classes)))
        self._buffers = {
            s.stream_id: StreamBuffer(s.length, rate)
            for s, rate in zip(recognizer.shapes, recognizer.rates_hz, strict=True)
        }
        self.stream_ids = tuple(self._buffers)
        self.window_s = recognizer.window.length_s

    def ingest(self, chunks: list[StreamChunk]) -> None:
        for chunk in chunks:
            if chunk.stream_id in self._buffers:
                self._buffers[chunk.stream_id].add(chunk)

    def forget(self, stream_id: str) -> None:
        """``stream_id`` stopped delivering: its window is gone until it has a full one again."""
        if stream_id in self._buffers:
            self._buffers[stream_id].clear()

    def ready(self, live: tuple[str, ...]) -> tuple[str, ...]:
        """Those of the ``live`` streams with a full window."""
        return tuple(s for s in live if s in self._buffers and self._buffers[s].full)

    def usable(self, devices: tuple[str, ...]) -> tuple[bool, str]:
        """Whether the checkpoint can decide from ``devices`` alone (``device_subsets``)."""
        return is_usable(self.recognizer.info, devices)

    def verdict(self, t: float, streams: tuple[str, ...] | None = None) -> WindowVerdict | None:
        """The verdict on the windows of ``streams`` (every stream with a full window when
        None); None when none of them has one."""
        streams = self.ready(self.stream_ids if streams is None else streams)
        if not streams:
            return None
        windows = {s: self._buffers[s].values[None] for s in streams}
        out = self.recognizer.classify(windows)
        return _verdict(
            t,
            out.scores[0].numpy().astype(float)[self._order],
            None if out.llr is None else out.llr[0].numpy()[:, self._order],
            None if out.attention is None else out.attention[0].numpy(),
            None if out.null is None else float(out.null[0]),
            streams,
        )


def decision_rule(settings: DecisionSettings) -> AgreementRule | EvidenceRule:
    """The rule ``settings.rule`` names, with ``settings``."""
    return EvidenceRule(settings) if settings.rule == "evidence" else AgreementRule(settings)


class OnlineRecognizer:
    """A backend and a decision rule, run every hop, on the streams that are live.

    Each hop it updates every stream's liveness (``recognition.liveness``), drops the window of
    a stream gone stale, and decides from the live streams with a full window, when the
    backend says they are enough (``sensing``). While they are not, nothing is decided, and
    the rule starts afresh when sensing returns: evidence from before a loss is not carried
    over it. ``changes`` are the streams' changes of state at the last hop. Whether a
    decision repeats the gesture instance going on is ``decisions.instances``'."""

    def __init__(
        self,
        backend: SensorlessBackend | ModelBackend,
        settings: DecisionSettings = DecisionSettings(),
        stream_ids: tuple[str, ...] = (),
    ) -> None:
        self.backend = backend
        self.settings = settings
        self.rule = decision_rule(settings)
        self.hop_s = settings.hop_s
        streams = getattr(backend, "stream_ids", stream_ids)
        self.liveness = StreamLiveness(streams, max(backend.window_s, 2 * STALE_AFTER_S))
        self.sensing = Sensing(False, (), "no stream has delivered yet")
        self.instances = Instances()
        self.ever_usable = False
        self.changes: list[StreamChange] = []

    @property
    def sensing_lost(self) -> str | None:
        """Why sensing is lost, once it had been usable; None while it is (or never was)."""
        return None if self.sensing.usable or not self.ever_usable else self.sensing.reason

    def update(self, t: float, chunks: list[StreamChunk]) -> Decision:
        self.changes = self.liveness.update(t, chunks)
        for change in self.changes:
            if change.state is not Liveness.LIVE:
                self.backend.forget(change.stream_id)
        self.backend.ingest(chunks)
        used = self.backend.ready(self.liveness.live())
        # watching no stream (a sensorless backend given none), there is nothing to lose
        usable, reason = (
            self.backend.usable(devices_of(used)) if self.liveness.states else (True, "")
        )
        if self.sensing.usable and not usable:
            self.rule = decision_rule(self.settings)
            self.instances.end()
        self.sensing = Sensing(usable, used, reason)
        self.ever_usable |= usable
        if not usable:
            return Decision(t, None, f"no decision: {reason}", None)
        verdict = self.backend.verdict(t, used)
        decision = self.rule.decide(verdict, t)
        self.instances.observe(
            t, None if verdict is None else shown_class(verdict.scores, verdict.null)
        )
        if decision.gesture is None:
            return decision
        return replace(decision, repeat=self.instances.accept(t, int(decision.gesture)))
