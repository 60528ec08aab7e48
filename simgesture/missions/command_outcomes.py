"""What the commands the commander accepted were about, by the one crediting rule that
credits the recogniser's decisions (``recognition.decisions.crediting``).

An accepted command is *intended* when the rule credits it as a hit of a gesture instance (it
names the class of a gesture being performed, or that ended at most the credit span before);
every other acceptance is *unintended*, and an unintended engine cut in the air or brake
release is a safety event. The first intended acceptance of an instance gives its latency from
the instance's onset. An instance accepted again is counted too: a one-shot command applied a
second time (a *duplicate*: Slow Down halving the speed twice), and any intended acceptance
after the instance ended (*late*: a Straight still moving the vehicle while Stop is performed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simgesture.recognition.decisions.crediting import CREDIT_S, credit
from simgesture.streams.types import Segment
from simgesture.vocabulary import MOTIONS, Command, Gesture

DANGEROUS = {
    Gesture.CUT_ENGINE_LEFT.label: "airborne_disarm_attempt",
    Gesture.CUT_ENGINE_RIGHT.label: "airborne_disarm_attempt",
    Gesture.RELEASE_BRAKE.label: "unintended_brake_release",
}
MOTION_COMMANDS = {c.value for c in MOTIONS}


@dataclass(frozen=True)
class Accepted:
    """One command the commander accepted."""

    time: float
    gesture: str  # the decided gesture's label
    command: str  # the command it gave (``Command`` value)
    airborne: bool  # the vehicle was in the air when it was accepted


@dataclass(frozen=True)
class CommandOutcomes:
    accepted: int
    unintended: int  # credited to no instance of their own class
    duplicates: int  # one-shot commands accepted again for one instance
    late: int  # intended acceptances after their instance ended
    latencies_from_onset: tuple[float, ...]  # per instance: onset -> first intended acceptance
    safety_events: tuple[tuple[float, str], ...]  # (time, kind) of the dangerous unintended

    @property
    def accuracy(self) -> float:
        """The intended share of the accepted commands; NaN when none was accepted."""
        return 1.0 - self.unintended / self.accepted if self.accepted else float("nan")

    @property
    def mean_latency_from_onset(self) -> float:
        lat = self.latencies_from_onset
        return float(np.mean(lat)) if lat else float("nan")

    def safety(self, kind: str) -> int:
        return sum(1 for _, k in self.safety_events if k == kind)


def safety_kind(gesture: str, airborne: bool) -> str | None:
    """The danger of accepting ``gesture`` unintended: an engine cut in the air, or a brake
    released; None for the others."""
    kind = DANGEROUS.get(gesture)
    if kind == "airborne_disarm_attempt" and not airborne:
        return None
    return kind


def command_outcomes(
    accepted: Sequence[Accepted], gestures: Sequence[Segment], within: float = CREDIT_S
) -> CommandOutcomes:
    """Judge ``accepted`` (in time order) against the deliberate ``gestures`` (in order of
    onset, Null left out) by the crediting rule with span ``within``."""
    names = sorted({s.label for s in gestures} | {a.gesture for a in accepted})
    index = {name: i for i, name in enumerate(names)}
    onsets = np.array([s.start for s in gestures], dtype=float)
    ends = np.array([s.end for s in gestures], dtype=float)
    credited = credit(
        np.array([a.time for a in accepted], dtype=float),
        np.array([index[a.gesture] for a in accepted], dtype=int),
        onsets,
        ends,
        np.array([index[s.label] for s in gestures], dtype=int),
        within,
    )
    seen: set[int] = set()
    latencies, safety = [], []
    duplicates = late = unintended = 0
    for a, instance, hit in zip(accepted, credited.instance, credited.hit, strict=True):
        if not hit:
            unintended += 1
            kind = safety_kind(a.gesture, a.airborne)
            if kind is not None:
                safety.append((a.time, kind))
            continue
        instance = int(instance)
        if a.time > ends[instance]:
            late += 1
        if instance in seen:
            duplicates += a.command not in MOTION_COMMANDS and a.command != Command.STOP.value
            continue
        seen.add(instance)
        latencies.append(a.time - float(onsets[instance]))
    return CommandOutcomes(
        accepted=len(accepted),
        unintended=unintended,
        duplicates=duplicates,
        late=late,
        latencies_from_onset=tuple(latencies),
        safety_events=tuple(safety),
    )
