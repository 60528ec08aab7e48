"""The online decision rule replayed over recorded sessions, and what the loop would see.

``hop_scores`` classifies the window ending at every hop of a synchronised session in a few
large batches; ``replay`` runs the decision rule over those scores for given per-class margins;
``count`` scores the decisions against the session's labelled segments by the crediting rule
the mission score uses (``recognition.crediting``):

- a gesture *instance* (a segment of a class) is *hit* when a decision of its class is
  credited to it (between its onset and ``credit_s`` after its end);
- a decision credited to a gesture of another class is a *misreading*; one credited to no
  gesture is a *false activation*;
- hops whose window touches a synchronisation segment or a label the recogniser does not
  know are left out: a decision there may hit a gesture but is never a false activation or
  a misreading, and their time is not Null time;
- Null time is the hop time outside every credit span (and outside those hops): the time the
  operator gestures nothing, however little of it a densely gestured session holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from simgesture.recognition.data.windows import WindowSettings, session_windows
from simgesture.recognition.decisions.crediting import CREDIT_S, credit
from simgesture.recognition.decisions.crediting import null_minutes as null_time
from simgesture.recognition.decisions.evidence import evidence_decisions
from simgesture.recognition.decisions.rules import AgreementRule, DecisionSettings, screen
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.streams.types import Manifest, Session


@dataclass(frozen=True)
class HopScores:
    """One session as the loop sees it: the fused scores of the window ending at each hop,
    and the ground truth on the same timeline."""

    key: str  # "participant/session"
    times: np.ndarray  # (H,) s, the end of each window
    scores: np.ndarray  # (H, N) fused gesture scores
    excluded: np.ndarray  # (H,) bool: the window touches a sync or unknown segment
    onsets: np.ndarray  # (G,) s, gesture instances
    ends: np.ndarray  # (G,) s
    classes: np.ndarray  # (G,) class index of each instance
    null: np.ndarray | None = None  # (H,) fused Null scores, from a recogniser with a Null class


def hop_scores(
    recognizer: Recognizer,
    session: Session,
    manifest: Manifest,
    hop_s: float = DecisionSettings.hop_s,
) -> HopScores:
    """The recogniser's scores for the window ending at every multiple of ``hop_s`` at which
    every stream has a full window, classified in batches."""
    missing = [s for s in recognizer.stream_ids if s not in session.streams]
    if missing:
        raise ValueError(
            f"session {session.key} lacks the checkpoint's stream(s) {', '.join(missing)}"
        )
    length = recognizer.window.length_s
    windows = session_windows(
        session,
        manifest,
        recognizer.stream_ids,
        WindowSettings(length, hop_s, recognizer.window.threshold),
    )
    output = recognizer.classify(windows.inputs)
    scores = output.scores.numpy().astype(float)
    null = None if output.null is None else output.null.numpy().astype(float)
    times = windows.starts + length
    known = [s for s in session.labels if s.label in recognizer.classes]
    other = [
        s
        for s in session.labels
        if s.label not in recognizer.classes and s.label != manifest.null_label
    ]
    excluded = np.zeros(len(times), dtype=bool)
    for s in other:
        excluded |= (times - length < s.end) & (times > s.start)
    return HopScores(
        session.key,
        times,
        scores,
        excluded,
        np.array([s.start for s in known]),
        np.array([s.end for s in known]),
        np.array([recognizer.classes.index(s.label) for s in known], dtype=int),
        null,
    )


def replay(hops: HopScores, settings: DecisionSettings) -> tuple[np.ndarray, np.ndarray]:
    """The decisions the rule of ``settings`` takes over a session's hops: (times, class
    indices)."""
    if settings.rule == "evidence":
        return evidence_decisions(hops.times, hops.scores, settings, null=hops.null)
    codes = screen(hops.scores, settings, hops.null)
    rule = AgreementRule(settings)
    times, classes = [], []
    for t, code in zip(hops.times.tolist(), codes.tolist(), strict=True):
        accepted, _ = rule.admit(code, t)
        if accepted is not None:
            times.append(t)
            classes.append(accepted)
    return np.array(times, dtype=float), np.array(classes, dtype=int)


@dataclass(frozen=True)
class LoopCounts:
    """Per class (by index): instances, hits, and the decisions of that class that were
    false activations or misreadings."""

    instances: np.ndarray  # (N,) int
    hits: np.ndarray  # (N,) int
    false_activations: np.ndarray  # (N,) int: decisions of the class credited to no gesture
    misreadings: np.ndarray  # (N,) int: decisions of the class credited to another's gesture
    null_minutes: float

    def __add__(self, other: LoopCounts) -> LoopCounts:
        return LoopCounts(
            self.instances + other.instances,
            self.hits + other.hits,
            self.false_activations + other.false_activations,
            self.misreadings + other.misreadings,
            self.null_minutes + other.null_minutes,
        )

    @property
    def recall(self) -> np.ndarray:
        """(N,) hits / instances; NaN for a class without instances."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.instances > 0, self.hits / self.instances, np.nan)

    def _per_null_minute(self, counts: np.ndarray) -> np.ndarray:
        """Counts per Null minute; without Null time, 0 where there are none and infinite
        where there are some (the limit: no budget admits them)."""
        if self.null_minutes > 0:
            return counts / self.null_minutes
        return np.where(counts > 0, np.inf, 0.0)

    @property
    def fa_per_min(self) -> np.ndarray:
        """(N,) false activations of each class per Null minute (the loop's definition)."""
        return self._per_null_minute(self.false_activations)

    @property
    def unwanted_per_min(self) -> np.ndarray:
        """(N,) decisions of each class that were not wanted (false activations and
        misreadings) per Null minute: what the operating points budget."""
        return self._per_null_minute(self.false_activations + self.misreadings)

    @property
    def overall_recall(self) -> float:
        return float(self.hits.sum() / self.instances.sum())

    @property
    def overall_fa_per_min(self) -> float:
        return float(self.fa_per_min.sum())

    @property
    def overall_unwanted_per_min(self) -> float:
        return float(self.unwanted_per_min.sum())


def count(
    hops: HopScores,
    times: np.ndarray,
    classes: np.ndarray,
    n_classes: int,
    hop_s: float = DecisionSettings.hop_s,
    credit_s: float = CREDIT_S,
) -> LoopCounts:
    """Hits, false activations and misreadings of decisions (``times``, ``classes``) in one
    session."""
    order = np.argsort(hops.onsets, kind="stable")
    onsets, ends, truth = hops.onsets[order], hops.ends[order], hops.classes[order]
    credited = credit(times, classes, onsets, ends, truth, credit_s)
    decision_hop = np.searchsorted(hops.times, times)
    counted = ~hops.excluded[decision_hop] if len(times) else np.zeros(0, dtype=bool)
    hit = np.zeros(len(onsets), dtype=bool)
    hit[credited.instance[credited.hit]] = True
    return LoopCounts(
        np.bincount(truth, minlength=n_classes),
        np.bincount(truth[hit], minlength=n_classes),
        np.bincount(classes[counted & credited.false_activation], minlength=n_classes),
        np.bincount(classes[counted & credited.misreading], minlength=n_classes),
        null_time(hops.times, onsets, ends, hop_s, credit_s, counted=~hops.excluded),
    )


def loop_counts(
    sessions: Sequence[HopScores], settings: DecisionSettings, credit_s: float = CREDIT_S
) -> LoopCounts:
    """The decision rule replayed over every session, its counts summed."""
    if not sessions:
        raise ValueError("no sessions to replay")
    n_classes = sessions[0].scores.shape[1]
    total = None
    for hops in sessions:
        counts = count(hops, *replay(hops, settings), n_classes, settings.hop_s, credit_s)
        total = counts if total is None else total + counts
    if total.instances.sum() == 0:
        raise ValueError("the sessions hold no gesture of any class the recogniser knows")
    return total


def with_margins(settings: DecisionSettings, margins: Sequence[float]) -> DecisionSettings:
    """``settings`` with exactly these per-class margins (no floor under them)."""
    return replace(settings, min_margin=0.0, class_margins=tuple(float(m) for m in margins))
