"""How the recogniser answered the operator's deliberate gestures in one run
(``GestureOutcomes``): each gesture accepted as intended, accepted as another command (and
perhaps corrected) or missed; misreadings, false activations per Null minute, latencies and
the edit distance of the decided commands against the performed ones."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simgesture.recognition.decisions.crediting import CREDIT_S, credit, hop_grid, null_minutes
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.streams.types import Segment
from simgesture.vocabulary import NULL_LABEL

# Which gesture each decision was about is ``recognition.crediting``'s rule, the one offline
# replay uses too.


@dataclass(frozen=True)
class GestureOutcomes:
    """How the recogniser answered the deliberate (non-Null) gestures of one run.

    Each gesture instance counts once, in one of three: *accepted as another command* when
    some decision credited to it named another command (even if the right one followed: that
    one is also *corrected*), else *accepted as intended* when one named it, else *missed*.
    Every decision credited to a gesture of another class is a *misreading*; a decision
    credited to no gesture is a *false activation*."""

    performed: int
    accepted_intended: int  # named right, never wrong
    accepted_other: int  # named wrong at least once
    corrected: int  # of accepted_other: named right too
    missed: int
    misreadings: int  # decisions credited to a gesture of another class
    false_activations: int  # decisions credited to no gesture
    null_minutes: float  # hop time outside every credit span (``crediting.null_minutes``)
    latencies_from_end: tuple[float, ...]  # gesture end -> first intended decision, s (< 0:
    # decided before the operator finished)
    edit_distance: int  # Levenshtein distance, the decided commands against the performed

    @property
    def recall(self) -> float:
        """Gestures decided as intended (corrected ones too) / performed: 0 when nothing was
        recognised, NaN when nothing was performed."""
        hits = self.accepted_intended + self.corrected
        return hits / self.performed if self.performed else math.nan

    @property
    def false_activations_per_null_minute(self) -> float:
        return self.false_activations / self.null_minutes if self.null_minutes > 0 else math.nan

    @property
    def false_activations_per_null_hour(self) -> float:
        return 60.0 * self.false_activations_per_null_minute

    @property
    def median_latency_from_end(self) -> float:
        return float(np.median(self.latencies_from_end)) if self.latencies_from_end else math.nan

    @property
    def p95_latency_from_end(self) -> float:
        if not self.latencies_from_end:
            return math.nan
        return float(np.percentile(self.latencies_from_end, 95))

    @property
    def levenshtein_accuracy(self) -> float:
        """1 - edit distance / performed gestures (continuous gesture recognition's figure;
        below 0 when more is decided wrongly than was performed); NaN: none performed."""
        return 1.0 - self.edit_distance / self.performed if self.performed else math.nan


def deliberate_gestures(labels: Sequence[Segment]) -> list[Segment]:
    """The operator's gesture segments in order of onset, Null (idle) left out; checked to be
    well formed."""
    gestures = sorted((s for s in labels if s.label != NULL_LABEL), key=lambda s: s.start)
    for segment in gestures:
        if not segment.start <= segment.end:
            raise ValueError(f"gesture segment {segment} ends before it starts")
    return gestures


def levenshtein(a: Sequence[str], b: Sequence[str]) -> int:
    """The least insertions, deletions and substitutions that turn ``a`` into ``b``."""
    previous = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        current = [i]
        for j, y in enumerate(b, start=1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (x != y)))
        previous = current
    return previous[-1]


def decided_commands(labels: Sequence[str], instances: Sequence[int]) -> list[str]:
    """The command sequence the decisions give: a decision that repeats the one before it
    (the same command, about the same gesture instance) is the same command held, not another."""
    sequence, last = [], None
    for label, instance in zip(labels, instances, strict=True):
        if instance < 0 or (label, instance) != last:
            sequence.append(label)
        last = (label, instance)
    return sequence


def gesture_outcomes(
    labels: Sequence[Segment],
    decisions: Sequence[tuple[float, str]],
    end_time: float,
    within: float = CREDIT_S,
    hop_s: float = DecisionSettings.hop_s,
    decidable: np.ndarray | None = None,
    repeats: Sequence[bool] | None = None,
) -> GestureOutcomes:
    """Score the recogniser's ``decisions`` ((time, gesture label), in time order) against the
    operator's ``labels`` over a run that ended at ``end_time``, decided every ``hop_s``.
    ``decidable``: the hop times at which a decision was possible (a window classified); only
    they count as Null time (None: every hop of the grid). ``repeats``: per decision, whether
    it repeats the gesture instance going on (``decisions.instances``): the same command held,
    so it recognises a gesture but is no new misreading or false activation.

    A gesture counts as performed once it has ended by ``end_time`` (the one cut off by a
    time-out had no fair chance) or once a decision was credited to it."""
    if end_time < 0 or within < 0:
        raise ValueError(f"end_time and within must be >= 0, got {end_time} and {within}")
    gestures = deliberate_gestures(labels)
    for t, label in decisions:
        if label == NULL_LABEL:
            raise ValueError(f"a decision at {t} s names {NULL_LABEL!r}, which is no command")
    names = sorted({s.label for s in gestures} | {label for _, label in decisions})
    index = {name: i for i, name in enumerate(names)}
    onsets = np.array([s.start for s in gestures], dtype=float)
    ends = np.array([s.end for s in gestures], dtype=float)
    times = np.array([t for t, _ in decisions], dtype=float)
    credited = credit(
        times,
        np.array([index[label] for _, label in decisions], dtype=int),
        onsets,
        ends,
        np.array([index[s.label] for s in gestures], dtype=int),
        within,
    )
    heard = set(credited.instance.tolist())
    performed = [g for g in range(len(gestures)) if ends[g] <= end_time or g in heard]
    intended = other = corrected = missed = 0
    latencies = []
    for g in performed:
        mine = credited.instance == g
        right, wrong = mine & credited.hit, mine & ~credited.hit
        if right.any():
            latencies.append(float(times[right].min() - ends[g]))
        if wrong.any():
            other += 1
            corrected += bool(right.any())
        elif right.any():
            intended += 1
        else:
            missed += 1
    fresh = np.ones(len(decisions), bool) if repeats is None else ~np.asarray(repeats, bool)
    # the sequence collapses a command held over one gesture itself (``decided_commands``):
    # a repeat that answers the operator's next performance of it is that gesture's command
    sequence = decided_commands([label for _, label in decisions], credited.instance.tolist())
    return GestureOutcomes(
        performed=len(performed),
        accepted_intended=intended,
        accepted_other=other,
        corrected=corrected,
        missed=missed,
        misreadings=int((credited.misreading & fresh).sum()),
        false_activations=int((credited.false_activation & fresh).sum()),
        null_minutes=null_minutes(
            hop_grid(end_time, hop_s) if decidable is None else np.asarray(decidable, float),
            onsets,
            ends,
            hop_s,
            within,
        ),
        latencies_from_end=tuple(latencies),
        edit_distance=levenshtein([gestures[g].label for g in performed], sequence),
    )
