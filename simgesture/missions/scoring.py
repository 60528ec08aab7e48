"""Score terms: small named functions over what happened in an episode, unscaled."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np


class EventCounter:
    """Counts the times a per-step flag switches on: a collision or breach is one event
    however long it lasts, and so is contact that chatters on and off within
    ``merge_within`` steps. Updated step by step, so a running score costs nothing."""

    def __init__(self, merge_within: int = 0) -> None:
        self.merge_within, self.count = merge_within, 0
        self._off_for = merge_within + 1

    def update(self, flag: bool) -> None:
        if flag:
            self.count += self._off_for > self.merge_within
            self._off_for = 0
        else:
            self._off_for += 1


@dataclass
class Trace:
    """What the episode loop records for scoring."""

    positions: list[tuple[float, float, float]] = field(default_factory=list)
    collisions: EventCounter = field(default_factory=EventCounter)
    breaches: EventCounter = field(default_factory=EventCounter)
    operator_distances: list[float] = field(default_factory=list)
    goal_times: dict[str, float] = field(default_factory=dict)  # waypoint / photo -> time done
    photos: list[tuple[float, bool]] = field(default_factory=list)  # (time, shows its target)
    accepted: list[tuple[float, str, str | None]] = field(default_factory=list)  # (t, decided,
    # intended gesture label or None when the operator performed nothing)
    onsets: dict[int, float] = field(default_factory=dict)  # gesture instance -> onset time
    latencies: list[float] = field(default_factory=list)  # onset -> accepted command
    safety_events: list[tuple[float, str]] = field(default_factory=list)  # (t, kind)
    finished_at: float | None = None


def path_length(positions: list[tuple[float, float, float]]) -> float:
    p = np.asarray(positions)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def shortest_path(start: tuple[float, float, float],
                  goals: list[tuple[float, float, float]]) -> float:
    points = [start, *goals]
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(points)))


def unintended_commands(trace: Trace) -> int:
    """Accepted commands the operator did not intend (a different or no gesture)."""
    return sum(1 for _, decided, intended in trace.accepted if decided != intended)


def false_activations(trace: Trace) -> int:
    """Accepted commands while the operator performed no gesture at all."""
    return sum(1 for _, _, intended in trace.accepted if intended is None)


def safety_events(trace: Trace, kind: str) -> int:
    """How many unintended commands of a dangerous ``kind`` were accepted."""
    return sum(1 for _, k in trace.safety_events if k == kind)


def recognition_accuracy(trace: Trace) -> float:
    """In the loop: the share of accepted commands that were the intended gesture."""
    if not trace.accepted:
        return float("nan")
    return 1.0 - unintended_commands(trace) / len(trace.accepted)


def decision_latency(trace: Trace) -> float:
    return float(np.mean(trace.latencies)) if trace.latencies else float("nan")


def photos_on_target(trace: Trace) -> int:
    return sum(1 for _, good in trace.photos if good)
