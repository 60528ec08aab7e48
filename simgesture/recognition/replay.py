"""The online decision rule replayed over recorded sessions, and what the loop would see.

``hop_scores`` classifies the window ending at every hop of a synchronised session in a few
large batches; ``replay`` runs the decision rule over those scores for given per-class margins;
``count`` scores the decisions against the session's labelled segments:

- a gesture *instance* (a segment of a class) is *hit* when a decision of its class falls
  between its onset and ``credit_s`` after its end (``decision.ATTRIBUTION_S`` by default);
- any other decision is a *false activation*: a *Null* one when no gesture is within its
  credit span at all, a *wrong-class* one when another class's gesture is;
- hops whose window touches a synchronisation segment or a label the recogniser does not
  know are left out: their decisions count for nothing and their time is not Null time;
- Null time is the hop time outside every gesture (and outside those hops): the time the
  operator gestures nothing, however little of it a densely gestured session holds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from simgesture.recognition.checkpoint import Recognizer
from simgesture.recognition.decision import (
    ATTRIBUTION_S,
    AgreementRule,
    DecisionSettings,
    screen,
)
from simgesture.recognition.evidence import evidence_decisions
from simgesture.recognition.windows import WindowSettings, session_windows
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
        accepted, _, _ = rule.admit(code, t)
        if accepted is not None:
            times.append(t)
            classes.append(accepted)
    return np.array(times, dtype=float), np.array(classes, dtype=int)


@dataclass(frozen=True)
class LoopCounts:
    """Per class (by index): instances, hits, and the false activations of that class."""

    instances: np.ndarray  # (N,) int
    hits: np.ndarray  # (N,) int
    null_fa: np.ndarray  # (N,) int: decisions of the class with no gesture going on
    wrong_fa: np.ndarray  # (N,) int: decisions of the class during another class's gesture
    null_minutes: float

    def __add__(self, other: LoopCounts) -> LoopCounts:
        return LoopCounts(
            self.instances + other.instances,
            self.hits + other.hits,
            self.null_fa + other.null_fa,
            self.wrong_fa + other.wrong_fa,
            self.null_minutes + other.null_minutes,
        )

    @property
    def recall(self) -> np.ndarray:
        """(N,) hits / instances; NaN for a class without instances."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.instances > 0, self.hits / self.instances, np.nan)

    @property
    def fa_per_min(self) -> np.ndarray:
        """(N,) false activations of each class (Null and wrong-class) per Null minute."""
        return (self.null_fa + self.wrong_fa) / self.null_minutes

    @property
    def overall_recall(self) -> float:
        return float(self.hits.sum() / self.instances.sum())

    @property
    def overall_fa_per_min(self) -> float:
        return float(self.fa_per_min.sum())


def count(
    hops: HopScores,
    times: np.ndarray,
    classes: np.ndarray,
    n_classes: int,
    hop_s: float = DecisionSettings.hop_s,
    credit_s: float = ATTRIBUTION_S,
) -> LoopCounts:
    """Hits and false activations of decisions (``times``, ``classes``) in one session."""
    span_end = hops.ends + credit_s
    # (G, D): decision d falls in instance g's credit span
    inside = (times[None, :] >= hops.onsets[:, None]) & (times[None, :] <= span_end[:, None])
    own = inside & (classes[None, :] == hops.classes[:, None])
    hit = own.any(axis=1)
    decision_hop = np.searchsorted(hops.times, times)
    counted = ~hops.excluded[decision_hop] if len(times) else np.zeros(0, dtype=bool)
    false = counted & ~own.any(axis=0)
    during = inside.any(axis=0)
    hop_in_gesture = (
        (hops.times[None, :] >= hops.onsets[:, None]) & (hops.times[None, :] < hops.ends[:, None])
    ).any(axis=0)
    null_hops = ~hop_in_gesture & ~hops.excluded
    return LoopCounts(
        np.bincount(hops.classes, minlength=n_classes),
        np.bincount(hops.classes[hit], minlength=n_classes),
        np.bincount(classes[false & ~during], minlength=n_classes),
        np.bincount(classes[false & during], minlength=n_classes),
        float(null_hops.sum()) * hop_s / 60.0,
    )


def loop_counts(
    sessions: Sequence[HopScores], settings: DecisionSettings, credit_s: float = ATTRIBUTION_S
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
    if total.null_minutes <= 0:
        raise ValueError("the sessions hold no Null time to count false activations in")
    return total


def with_margins(settings: DecisionSettings, margins: Sequence[float]) -> DecisionSettings:
    """``settings`` with exactly these per-class margins (no floor under them)."""
    return replace(settings, min_margin=0.0, class_margins=tuple(float(m) for m in margins))
