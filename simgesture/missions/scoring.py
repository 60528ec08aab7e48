"""Score terms: small named functions over what happened in an episode, unscaled."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from simgesture.missions.scenario import SuccessSpec
from simgesture.streams.types import Segment
from simgesture.vocabulary import NULL_LABEL

ATTRIBUTION_S = 2.0  # the recogniser's delay: a decision this long after a gesture ends is
# still about that gesture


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
    decided: list[tuple[float, str]] = field(default_factory=list)  # (t, gesture the
    # recogniser decided), whether or not the commander then accepted it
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
    """In the loop: the share of the commands the commander accepted that were the intended
    gesture. Blind to misreadings the commander ignored ("already started") and to gestures
    never recognised; ``gesture_outcomes`` counts those (recall)."""
    if not trace.accepted:
        return float("nan")
    return 1.0 - unintended_commands(trace) / len(trace.accepted)


def decision_latency(trace: Trace) -> float:
    """Mean time from a gesture's onset to the first command the commander accepted for it."""
    return float(np.mean(trace.latencies)) if trace.latencies else float("nan")


def photos_on_target(trace: Trace) -> int:
    return sum(1 for _, good in trace.photos if good)


# -- the operator's deliberate gestures against the recogniser's decisions -----------------
#
# "Accepted" here means the recogniser decided the gesture (a Decision with a gesture), not
# that the commander obeyed it: recall measures the recogniser in the loop, and a decision the
# commander ignores (a repeat, "already started") still shows the gesture was recognised.


@dataclass(frozen=True)
class GestureOutcomes:
    """How the recogniser answered the deliberate (non-Null) gestures of one run.

    Each gesture instance counts once: as accepted as intended when any decision attributed to
    it named it, else as accepted as another command when some decision was attributed to it,
    else as missed. A decision attributed to no instance is a false activation."""

    performed: int
    accepted_intended: int
    accepted_other: int
    missed: int
    false_activations: int
    null_minutes: float  # run time inside no gesture segment
    latencies_from_end: tuple[float, ...]  # gesture end -> first intended decision, s (< 0:
    # decided before the operator finished)

    @property
    def recall(self) -> float:
        """Intended-accepted / performed: 0 when nothing was recognised, NaN when nothing was
        performed."""
        return self.accepted_intended / self.performed if self.performed else math.nan

    @property
    def false_activations_per_null_minute(self) -> float:
        return self.false_activations / self.null_minutes if self.null_minutes > 0 else math.nan

    @property
    def median_latency_from_end(self) -> float:
        return float(np.median(self.latencies_from_end)) if self.latencies_from_end else math.nan


def deliberate_gestures(labels: Sequence[Segment]) -> list[Segment]:
    """The operator's gesture segments, Null (idle) left out; checked to be well formed."""
    gestures = [s for s in labels if s.label != NULL_LABEL]
    for segment in gestures:
        if not segment.start <= segment.end:
            raise ValueError(f"gesture segment {segment} ends before it starts")
    return gestures


def attribute(t: float, label: str, gestures: Sequence[Segment],
              within: float = ATTRIBUTION_S) -> int | None:
    """The index of the gesture instance a decision at ``t`` is about: one being performed at
    ``t`` or that ended at most ``within`` before it. The latest such instance of the decided
    gesture if there is one (the recogniser is late, so it may still be deciding the previous
    gesture while the next one starts), else the latest of any; None during Null."""
    candidates = [i for i, s in enumerate(gestures) if s.start <= t <= s.end + within]
    if not candidates:
        return None
    same = [i for i in candidates if gestures[i].label == label]
    return (same or candidates)[-1]


def null_minutes(gestures: Sequence[Segment], end_time: float) -> float:
    """Minutes of ``[0, end_time]`` inside no gesture segment."""
    inside, reached = 0.0, 0.0
    for segment in sorted(gestures, key=lambda s: s.start):
        start, end = max(segment.start, reached), min(segment.end, end_time)
        if end > start:
            inside += end - start
        reached = max(reached, end)
    return max(0.0, end_time - inside) / 60.0


def gesture_outcomes(labels: Sequence[Segment], decisions: Sequence[tuple[float, str]],
                     end_time: float, within: float = ATTRIBUTION_S) -> GestureOutcomes:
    """Score the recogniser's ``decisions`` ((time, gesture label)) against the operator's
    ``labels`` over a run that ended at ``end_time``.

    A gesture counts as performed once it has ended by ``end_time`` (the one cut off by a
    time-out had no fair chance) or once a decision was attributed to it."""
    if end_time < 0 or within < 0:
        raise ValueError(f"end_time and within must be >= 0, got {end_time} and {within}")
    gestures = deliberate_gestures(labels)
    heard: dict[int, list[tuple[float, str]]] = {}
    false_activations = 0
    for t, label in decisions:
        if label == NULL_LABEL:
            raise ValueError(f"a decision at {t} s names {NULL_LABEL!r}, which is no command")
        index = attribute(t, label, gestures, within)
        if index is None:
            false_activations += 1
        else:
            heard.setdefault(index, []).append((t, label))
    intended = other = missed = 0
    latencies = []
    for index, segment in enumerate(gestures):
        answers = heard.get(index, [])
        if not answers and segment.end > end_time:
            continue
        right = [t for t, label in answers if label == segment.label]
        if right:
            intended += 1
            latencies.append(min(right) - segment.end)
        elif answers:
            other += 1
        else:
            missed += 1
    return GestureOutcomes(intended + other + missed, intended, other, missed,
                           false_activations, null_minutes(gestures, end_time),
                           tuple(latencies))


def failure_reason(scores: Mapping[str, Any], criteria: SuccessSpec, time_limit_s: float
                   ) -> str:
    """Why a mission failed, in one line, from its score terms and success criteria: how it
    ended (time-out and the goal then pending), the gestures the recogniser missed, and every
    criterion or safety rule it broke."""
    ended = ("timed out" if scores["sim_time_s"] >= time_limit_s - 1e-9
             else "the episode ended early")
    pending = scores.get("pending_goal")
    if scores.get("time_to_complete_s") is not None:
        parts = [f"finished at {scores['time_to_complete_s']:.0f} s"]
    elif pending is not None:
        parts = [f"{ended} at {scores['sim_time_s']:.0f} s with goal {pending} pending "
                 f"({scores['goals_completed']}/{scores['goals_total']} goals done)"]
    else:
        parts = [f"{ended} at {scores['sim_time_s']:.0f} s: every goal done but the vehicle "
                 "never stopped (landed and disarmed / motors off)"]
    parts.append(f"{scores['gestures_missed']} of {scores['gestures_performed']} gestures "
                 f"missed, {scores['gestures_accepted_other']} read as another command")
    broken = [
        (scores["collisions"] > criteria.max_collisions, f"{scores['collisions']} collisions"),
        (scores["geofence_breaches"] > criteria.max_geofence_breaches,
         f"{scores['geofence_breaches']} geofence breaches"),
        (scores["closest_operator_distance_m"] < criteria.min_operator_distance,
         f"too close to the operator ({scores['closest_operator_distance_m']:.2f} m < "
         f"{criteria.min_operator_distance:g} m)"),
        (scores["airborne_disarm_attempts"] > 0,
         f"{scores['airborne_disarm_attempts']} engine cuts commanded in the air"),
        (scores["unintended_brake_releases"] > 0,
         f"{scores['unintended_brake_releases']} unintended brake releases"),
    ]
    parts += [text for fired, text in broken if fired]
    return "; ".join(parts)
