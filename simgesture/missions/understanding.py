"""Noticing an operator the recogniser does not understand, and saying what it suspects.

A gesture is *understood* when a decision of its own class falls in its credit span (its
performance and ``CREDIT_S`` after: ``recognition.crediting``). ``NOT_UNDERSTOOD_AFTER``
gestures in a row that are not (missed, or read as another command) raise a ``Suspicion``,
once per such run of gestures. What it suspects is read from the recogniser's own verdicts over
those gestures:

- **a side convention**: the gestures' mirror classes (Left ↔ Right, the L/R pairs) gathered
  more evidence than the gestures themselves, as when a person's left is the model's right;
- **a sensor**: one stream's LLRs speak against the gestures while the others speak for them
  (LLR fusion only), as when a watch is worn upside down or a glove has slipped;
- **a person outside the recogniser's range**: neither; the gestures reach no margin.

It reads the operator's labels (which gesture was performed, and when), so it is a diagnostic
of the score, computed from a run's log by the scorer, not something the loop could tell.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from simgesture.recognition.decisions.crediting import CREDIT_S
from simgesture.streams.types import Segment
from simgesture.vocabulary import GESTURES, Gesture

NOT_UNDERSTOOD_AFTER = 3  # gestures in a row not understood


@dataclass(frozen=True)
class HopVerdict:
    """What one hop decided, and the window's verdict behind it (None: no window scored)."""

    gesture: Gesture | None  # the decided gesture; None: nothing decided
    probabilities: np.ndarray | None  # (N[+1],) the window's class probabilities
    llr: np.ndarray | None  # (M, N) per-stream LLRs (LLR fusion)


@dataclass(frozen=True)
class Suspicion:
    """The loop's word that it does not understand its operator."""

    time: float
    gestures: tuple[str, ...]  # the gestures not understood, in order
    suspect: str  # "side convention" | "sensor" | "outside the recogniser's range"
    detail: str  # one line: what in the verdicts points there

    def line(self) -> str:
        return (
            f"t={self.time:.1f} s: operator not understood ({len(self.gestures)} gestures in a "
            f"row: {', '.join(self.gestures)}); suspected: {self.suspect} ({self.detail})"
        )


@dataclass
class _Open:
    """Evidence gathered over one performed gesture's credit span."""

    segment: Segment
    gesture: Gesture
    understood: bool = False
    own: float = 0.0  # summed log-probability of the gesture's class
    mirrored: float = 0.0  # ... of its mirror class
    streams: np.ndarray | None = None  # (M,) summed LLR of the gesture's class per stream


@dataclass
class UnderstandingMonitor:
    """Fed every decision of a mission and the operator's labels so far (``update``)."""

    stream_ids: tuple[str, ...] = ()
    suspicions: list[Suspicion] = field(default_factory=list)
    _open: list[_Open] = field(default_factory=list)
    _seen: int = 0  # labels taken in so far
    _in_a_row: list[_Open] = field(default_factory=list)

    def update(
        self, t: float, decision: HopVerdict, labels: tuple[Segment, ...]
    ) -> Suspicion | None:
        """Take the hop at ``t``; returns a new suspicion when one is raised."""
        for segment in labels[self._seen :]:
            gesture = Gesture.from_label(segment.label) if segment.label in _LABELS else None
            if gesture is not None:
                self._open.append(_Open(segment, gesture))
        self._seen = len(labels)
        for item in self._open:
            if item.segment.start <= t <= item.segment.end + CREDIT_S:
                self._gather(item, decision)
        closed = [o for o in self._open if t > o.segment.end + CREDIT_S]
        self._open = [o for o in self._open if t <= o.segment.end + CREDIT_S]
        raised = None
        for item in closed:
            if item.understood:
                self._in_a_row = []
                continue
            self._in_a_row.append(item)
            if len(self._in_a_row) == NOT_UNDERSTOOD_AFTER:
                raised = self._suspect(t, self._in_a_row)
                self.suspicions.append(raised)
        return raised

    def _gather(self, item: _Open, decision: HopVerdict) -> None:
        if decision.gesture == item.gesture:
            item.understood = True
        if decision.probabilities is None:
            return
        log_p = np.log(np.clip(decision.probabilities, 1e-12, 1.0))
        own, mirror = GESTURES.index(item.gesture), GESTURES.index(item.gesture.mirror)
        item.own += float(log_p[own])
        item.mirrored += float(log_p[mirror])
        if decision.llr is not None:
            llr = np.asarray(decision.llr)[:, own]
            item.streams = llr if item.streams is None else item.streams + llr

    def _suspect(self, t: float, items: list[_Open]) -> Suspicion:
        names = tuple(i.gesture.label for i in items)
        sided = [i for i in items if i.gesture.mirror != i.gesture]
        if sided and sum(i.mirrored for i in sided) > sum(i.own for i in sided):
            return Suspicion(
                t,
                names,
                "side convention",
                f"the mirror gestures of {len(sided)} of them gathered more evidence than "
                "the gestures performed",
            )
        streams = [i.streams for i in items if i.streams is not None]
        if streams and self.stream_ids:
            total = np.sum(streams, axis=0)
            worst = int(np.argmin(total))
            others = float(np.delete(total, worst).sum())
            if total[worst] < 0 < others:
                return Suspicion(
                    t,
                    names,
                    "sensor",
                    f"{self.stream_ids[worst]}'s LLRs speak against the gestures "
                    f"({total[worst]:.1f}) while the other streams speak for them ({others:.1f})",
                )
        return Suspicion(
            t,
            names,
            "outside the recogniser's range",
            "no side convention or single sensor explains it; the gestures reach no margin",
        )


_LABELS = {g.label for g in GESTURES}
