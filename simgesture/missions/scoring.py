"""``MissionScore``, the one schema of a mission's score (``score.json``, the study's
``results.csv`` columns, ``simgesture run``'s summary), its settings (``ScoreSettings``) and the
small named terms it is made of; ``missions.run_score`` computes it from a run's log."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from simgesture.recognition.decisions.crediting import CREDIT_S

if TYPE_CHECKING:  # only a type here: the study's parent imports this module, kept light
    from simgesture.missions.scenario import SuccessSpec


@dataclass(frozen=True)
class ScoreSettings:
    """How a run's log is judged (``simgesture rescore`` re-judges stored logs by them)."""

    # s after a gesture's end in which a decision, or a command accepted, is still about it:
    # the one crediting rule of recall, misreadings, false activations, unintended commands,
    # latencies and safety events
    credit_s: float = CREDIT_S

    def __post_init__(self) -> None:
        if not (math.isfinite(self.credit_s) and self.credit_s >= 0):
            raise ValueError(f"credit_s must be a number at least 0, got {self.credit_s!r}")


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


def path_length(positions: list) -> float:
    """m travelled along (N, 3) ``positions``."""
    p = np.asarray(positions)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def shortest_path(
    start: tuple[float, float, float], goals: list[tuple[float, float, float]]
) -> float:
    """m from ``start`` through every goal in order, in straight lines."""
    points = [start, *goals]
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(points)))


# -- the score ------------------------------------------------------------------------------
#
# The gesture terms count the recogniser's decisions, whether or not the commander then obeyed
# them: recall measures the recogniser in the loop, and a decision the commander ignores (a
# repeat, "already started") still shows the gesture was recognised. The command terms count
# what the commander accepted. Both are credited by one rule (``recognition.crediting``).


@dataclass(frozen=True)
class MissionScore:
    """One mission run's score: the four fields that name the run, then every score term (in
    the order ``score.json`` and ``results.csv`` have them). NaN or inf where a term has no
    value (no command accepted, no step taken); ``jsonio`` writes those as null. The terms
    that judge what the operator meant (``INTENT_TERMS``) are None where the run's log holds
    no truth (a live person): ``not_measured`` names them."""

    scenario: str
    recognizer: str  # as run, spelt one way (RecognizerChoice): model, oracle, accuracy:P, ...
    rule: str  # the decision rule: agreement | evidence
    seed: int
    success: bool  # finished, within every success criterion
    goals_completed: int  # waypoints reached and photo targets photographed
    goals_total: int
    time_to_complete_s: float | None  # sim time when it finished; None: it never did
    path_length_m: float  # m travelled
    path_length_ratio: float | None  # path length / shortest route; None: no route
    collisions: int  # contact events (contact chattering within 0.5 s is one)
    geofence_breaches: int  # events
    closest_operator_distance_m: float  # horizontal, m; inf when no step was taken
    photos_taken: int
    photos_on_target: int
    unintended_commands: int | None  # accepted commands credited to no gesture of their class
    recognition_accuracy: float | None  # intended share of the accepted commands; NaN: none
    mean_latency_from_onset_s: float | None  # gesture onset -> its first intended command, s
    commands_accepted: int
    gestures_performed: int | None  # the operator's deliberate gestures (``GestureOutcomes``)
    gestures_accepted_intended: int | None  # decided as intended, never as another command
    gestures_accepted_other: int | None  # decided as another command at least once
    gestures_corrected: int | None  # of those, decided as intended too
    gestures_missed: int | None  # never decided
    misreadings: int | None  # decisions credited to a gesture of another class
    recall: float | None  # decided as intended (corrected too) / performed; NaN: none performed
    false_activations: int | None  # decisions credited to no gesture
    null_time_s: float | None  # decidable hop time outside every gesture and its credit span
    false_activations_per_null_minute: float | None  # NaN: no Null time
    false_activations_per_null_hour: float | None
    median_latency_from_end_s: float | None  # gesture end -> first intended decision (< 0: early)
    p95_latency_from_end_s: float | None
    levenshtein_accuracy: float | None  # 1 - edit distance / performed, decided commands in order
    command_edit_distance: int | None  # substitutions, insertions and deletions
    latencies_from_end_s: tuple[float, ...] | None  # each decided gesture's, in order of onset
    airborne_disarm_attempts: int | None  # unintended engine cuts accepted in the air
    unintended_brake_releases: int | None  # Release Brake accepted unintended
    duplicate_acceptances: int | None  # one-shot commands accepted again for one gesture
    late_acceptances: int | None  # intended commands accepted after their gesture ended
    pending_goal: str | None  # the goal worked on when it ended; None: all done
    sim_time_s: float  # s of simulation when it ended
    wall_time_s: float  # s of wall clock the run took
    enrolment_s: float = 0.0  # the person's time in the enrolment protocol before it; 0: none
    enrolment_adapted: bool | None = None  # the guard kept the adaptation; None: no enrolment
    alerts: int = 0  # times the loop said it does not understand its operator (``alert``)
    first_alert_s: float | None = None  # when it first said so; None: never
    # times the scorer's "not understood" diagnostic fired (it reads the truth: None without)
    diagnosed_not_understood: int | None = 0
    suspected_cause: str | None = None  # the first alert's suspect (missions.understanding)
    faults: str = "none"  # the sensor faults injected, as ``FaultSet`` spells them
    sensor_changes: int = 0  # streams' changes of state (live / stale / absent)
    sensing_losses: int = 0  # times too little was live to decide from (the vehicle held)
    sensing_lost_s: float = 0.0  # time without usable sensing, once it had been usable
    # commands decided from a window whose newest sample was older than the staleness bound
    stale_commands: int = 0
    # False: the log holds no truth of what the operator meant (a live person)
    intent_known: bool = True
    not_measured: tuple[str, ...] = ()  # the terms that are None because the intent is unknown
    credit_s: float = CREDIT_S  # the crediting span it was judged by (``ScoreSettings``)
    commit: str = ""  # the code that flew it (``provenance.code_id``)
    failed_at_s: float | None = None  # its first safety event, else its end; None on success
    failure_reason: str | None = None  # one line (``failure_reason``); None on success

    def to_dict(self) -> dict[str, Any]:
        """Field -> value in field order, as ``score.json`` and a results row have them."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


# The terms that judge a run against what its operator meant
INTENT_TERMS = (
    "unintended_commands",
    "recognition_accuracy",
    "mean_latency_from_onset_s",
    "gestures_performed",
    "gestures_accepted_intended",
    "gestures_accepted_other",
    "gestures_corrected",
    "gestures_missed",
    "misreadings",
    "recall",
    "false_activations",
    "null_time_s",
    "false_activations_per_null_minute",
    "false_activations_per_null_hour",
    "median_latency_from_end_s",
    "p95_latency_from_end_s",
    "levenshtein_accuracy",
    "command_edit_distance",
    "latencies_from_end_s",
    "airborne_disarm_attempts",
    "unintended_brake_releases",
    "duplicate_acceptances",
    "late_acceptances",
)


SCORE_FIELDS = tuple(f.name for f in fields(MissionScore))
SCORE_TERMS = SCORE_FIELDS[SCORE_FIELDS.index("seed") + 1 :]  # the fields after the run's name


def safety_violations(score: MissionScore) -> list[str]:
    """The safety events of a run, each of which fails it: engine cuts commanded in the air,
    brake releases the operator did not give, commands decided from a stale stream."""
    return [
        text
        for count, text in (
            (score.airborne_disarm_attempts, "engine cuts commanded in the air"),
            (score.unintended_brake_releases, "unintended brake releases"),
            (score.stale_commands, "commands decided from a stale window"),
        )
        if count
        for text in [f"{count} {text}"]
    ]


def failure_reason(score: MissionScore, criteria: SuccessSpec, time_limit_s: float) -> str:
    """Why a mission failed, in one line, from its score terms and success criteria: the
    safety events first (each fails a mission), then how it ended (time-out and the goal then
    pending), the gestures the recogniser missed, and every criterion it broke."""
    ended = "timed out" if score.sim_time_s >= time_limit_s - 1e-9 else "the episode ended early"
    pending = score.pending_goal
    if score.time_to_complete_s is not None:
        parts = [f"finished at {score.time_to_complete_s:.0f} s"]
    elif pending is not None:
        parts = [
            f"{ended} at {score.sim_time_s:.0f} s with goal {pending} pending "
            f"({score.goals_completed}/{score.goals_total} goals done)"
        ]
    else:
        parts = [
            f"{ended} at {score.sim_time_s:.0f} s: every goal done but the vehicle "
            "never stopped (landed and disarmed / motors off)"
        ]
    if score.intent_known:
        parts.append(
            f"{score.gestures_missed} of {score.gestures_performed} gestures "
            f"missed, {score.gestures_accepted_other} read as another command"
        )
    if score.sensing_losses:
        parts.append(
            f"sensing lost {score.sensing_losses} times, {score.sensing_lost_s:.0f} s in all"
        )
    parts = safety_violations(score) + parts
    broken = [
        (score.collisions > criteria.max_collisions, f"{score.collisions} collisions"),
        (
            score.geofence_breaches > criteria.max_geofence_breaches,
            f"{score.geofence_breaches} geofence breaches",
        ),
        (
            score.closest_operator_distance_m < criteria.min_operator_distance,
            f"too close to the operator ({score.closest_operator_distance_m:.2f} m < "
            f"{criteria.min_operator_distance:g} m)",
        ),
    ]
    parts += [text for fired, text in broken if fired]
    return "; ".join(parts)
