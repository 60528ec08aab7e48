"""Segment-level decisions: one per labelled gesture segment, from the windows that belong to it.

A gesture window belongs to the segment of its own label that it overlaps most; Null, sync and
unknown windows belong to none. Each segment is decided two ways:
- ``vote``: the majority of its windows' top classes; a tie goes to the tied class with the
  larger summed log-probability (then the lower class id);
- ``evidence``: the class with the largest sum over its windows of the fused log-probability
  (log-softmax of the fused scores); the margin is that sum's top minus its runner-up.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simgesture.recognition.data.metrics import macro_scores
from simgesture.recognition.data.windows import GESTURE, Windows
from simgesture.streams.types import Session

NO_SEGMENT = -1


@dataclass(frozen=True)
class SegmentTable:
    """Labelled gesture segments: where each lies and its class id."""

    keys: np.ndarray  # (S,) session key "P01/S1"
    starts: np.ndarray  # (S,) s
    ends: np.ndarray  # (S,) s
    labels: np.ndarray  # (S,) class id

    def __len__(self) -> int:
        return len(self.labels)


@dataclass(frozen=True)
class SegmentDecisions:
    """Per decided segment (one with at least one window), in segment order."""

    segments: np.ndarray  # (D,) index into the SegmentTable
    vote: np.ndarray  # (D,) class id
    evidence: np.ndarray  # (D,) class id
    margin: np.ndarray  # (D,) nats
    windows: np.ndarray  # (D,) how many windows it had


def log_softmax(scores: np.ndarray) -> np.ndarray:
    shifted = scores - scores.max(axis=1, keepdims=True)
    return shifted - np.log(np.exp(shifted).sum(axis=1, keepdims=True))


def assign_windows(
    starts: np.ndarray,
    length_s: float,
    labels: np.ndarray,
    gesture: np.ndarray,
    segment_starts: np.ndarray,
    segment_ends: np.ndarray,
    segment_labels: np.ndarray,
) -> np.ndarray:
    """Per window of one session, the index of its segment (``NO_SEGMENT`` for none): among
    the segments labelled as the window is, the one it overlaps most (the first of equals)."""
    overlap = np.minimum(starts[:, None] + length_s, segment_ends[None, :]) - np.maximum(
        starts[:, None], segment_starts[None, :]
    )
    candidate = (segment_labels[None, :] == labels[:, None]) & (overlap > 0)
    overlap = np.where(candidate, overlap, -np.inf)
    index = overlap.argmax(axis=1) if len(segment_labels) else np.zeros(len(starts), int)
    found = gesture & candidate.any(axis=1)
    return np.where(found, index, NO_SEGMENT)


def decide(scores: np.ndarray, segment: np.ndarray) -> SegmentDecisions:
    """Vote and evidence decisions of every segment that ``segment`` (per window, an index or
    ``NO_SEGMENT``) gives windows; ``scores`` (N, K) are the windows' fused scores."""
    logp = log_softmax(np.asarray(scores, dtype=float))
    classes = logp.shape[1]
    ids = np.unique(segment[segment != NO_SEGMENT])
    vote, evidence, margin, counts = [], [], [], []
    for s in ids:
        mine = segment == s
        evidence_sum = logp[mine].sum(axis=0)
        votes = np.bincount(logp[mine].argmax(axis=1), minlength=classes)
        tied = votes == votes.max()
        vote.append(int(np.where(tied, evidence_sum, -np.inf).argmax()))
        ranked = np.sort(evidence_sum)
        evidence.append(int(evidence_sum.argmax()))
        margin.append(float(ranked[-1] - ranked[-2]) if classes > 1 else float("inf"))
        counts.append(int(mine.sum()))
    return SegmentDecisions(
        ids.astype(int),
        np.array(vote, int),
        np.array(evidence, int),
        np.array(margin, float),
        np.array(counts, int),
    )


def session_segments(sessions: Sequence[Session], classes: Sequence[str]) -> SegmentTable:
    """The gesture segments (labels in ``classes``) of ``sessions``, in session order."""
    rows = [
        (s.key, seg.start, seg.end, list(classes).index(seg.label))
        for s in sessions
        for seg in s.labels
        if seg.label in classes
    ]
    keys, starts, ends, labels = zip(*rows, strict=True) if rows else ((), (), (), ())
    return SegmentTable(
        np.array(keys, dtype=str),
        np.array(starts, float),
        np.array(ends, float),
        np.array(labels, int),
    )


def window_segments(windows: Windows, table: SegmentTable) -> np.ndarray:
    """Per window, the index in ``table`` of the segment it belongs to, or ``NO_SEGMENT``."""
    out = np.full(len(windows), NO_SEGMENT)
    keys, gesture = windows.keys, windows.kinds == GESTURE
    for key in np.unique(keys):
        mine, theirs = np.flatnonzero(keys == key), np.flatnonzero(table.keys == key)
        if not len(theirs):
            continue
        local = assign_windows(
            windows.starts[mine],
            windows.length_s,
            windows.labels[mine],
            gesture[mine],
            table.starts[theirs],
            table.ends[theirs],
            table.labels[theirs],
        )
        out[mine] = np.where(local == NO_SEGMENT, NO_SEGMENT, theirs[np.maximum(local, 0)])
    return out


SEGMENT_KEYS = (
    "segment_vote_accuracy",
    "segment_vote_macro_f1",
    "segment_evidence_accuracy",
    "segment_evidence_macro_f1",
)


def segment_metrics(
    table: SegmentTable, decisions: SegmentDecisions, classes: int
) -> dict[str, float | int]:
    """Accuracy and macro F1 of both rules over the decided segments (NaN when none is), how
    many were decided, and how many had no window at all."""
    true = table.labels[decisions.segments]
    out: dict[str, float | int] = {
        "segments": len(decisions.segments),
        "segments_without_windows": len(table) - len(decisions.segments),
    }
    for rule, predicted in (("vote", decisions.vote), ("evidence", decisions.evidence)):
        scores = macro_scores(true, predicted, classes) if len(true) else {}
        out[f"segment_{rule}_accuracy"] = scores.get("accuracy", float("nan"))
        out[f"segment_{rule}_macro_f1"] = scores.get("macro_f1", float("nan"))
    return out


def window_and_trial_figures(
    scores: np.ndarray, windows: Windows, table: SegmentTable, classes: int
) -> tuple[float, float, int]:
    """From the fused ``scores`` of ``windows``: macro F1 over the gesture windows, per-trial
    accuracy of accumulated evidence over ``table``'s segments (NaN when none is decided),
    and how many segments were decided."""
    gesture = windows.kinds == GESTURE
    f1 = macro_scores(windows.labels[gesture], scores[gesture].argmax(axis=1), classes)
    decisions = decide(scores, window_segments(windows, table))
    true = table.labels[decisions.segments]
    accuracy = float((decisions.evidence == true).mean()) if len(true) else float("nan")
    return f1["macro_f1"], accuracy, len(true)
