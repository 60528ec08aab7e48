"""A mission's score as a pure function of its run log (``score_run``).

The loop only appends to the log; this module reads it back: the vehicle's track (path,
contacts, breaches, closest approach), the goals done, the commands accepted and the
decisions made, the sensing, and, kept apart, the truth of what the operator performed. One
crediting rule (``recognition.decisions.crediting``) judges both the decisions and the
accepted commands; where the log holds no truth (a live person, a recorded session without
labels) every figure that needs it is None and named in ``not_measured``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from simgesture.missions.command_outcomes import Accepted, command_outcomes
from simgesture.missions.gesture_outcomes import deliberate_gestures, gesture_outcomes
from simgesture.missions.scoring import (
    INTENT_TERMS,
    EventCounter,
    MissionScore,
    ScoreSettings,
    failure_reason,
    path_length,
    safety_violations,
    shortest_path,
)
from simgesture.missions.understanding import HopVerdict, UnderstandingMonitor
from simgesture.recognition.decisions.liveness import STALE_AFTER_S
from simgesture.recognition.decisions.rules import softmax, with_null_column
from simgesture.runlog.reader import RunLog
from simgesture.runlog.schema import (
    ALERT,
    COMMAND,
    END,
    ENROLMENT,
    GOAL_DONE,
    HOP,
    PHOTO,
    TRUTH,
    VEHICLE,
)
from simgesture.streams.types import Segment
from simgesture.teleop.commander import Event
from simgesture.vocabulary import Gesture

if TYPE_CHECKING:  # only a type here: the study's parent imports this module, kept light
    from simgesture.missions.scenario import Scenario

CONTACT_CHATTER_S = 0.5  # contacts closer together than this are one collision


@dataclass(frozen=True)
class Track:
    """The vehicle's control steps as the log holds them."""

    positions: list[list[float]]
    collided: list[int]
    breach: list[int]

    @classmethod
    def of(cls, log: RunLog) -> Track:
        positions: list[list[float]] = []
        collided: list[int] = []
        breach: list[int] = []
        for batch in log.of(VEHICLE):
            positions += batch["position"]
            collided += batch["collided"]
            breach += batch["breach"]
        return cls(positions, collided, breach)

    def events(self, flags: list[int], merge_within: int) -> int:
        counter = EventCounter(merge_within)
        for flag in flags:
            counter.update(bool(flag))
        return counter.count

    def closest(self, operator_xy: tuple[float, float]) -> float:
        if not self.positions:
            return math.inf
        p = np.asarray(self.positions)
        return float(np.hypot(p[:, 0] - operator_xy[0], p[:, 1] - operator_xy[1]).min())


def hop_verdict(hop: dict[str, Any]) -> HopVerdict:
    """A hop record's decision and the probabilities and LLRs of its window."""
    label = hop["decision"]["gesture"]
    verdict = hop["verdict"]
    probabilities = llr = None
    if verdict is not None:
        probabilities = softmax(with_null_column(np.asarray(verdict["scores"]), verdict["null"]))
        llr = None if verdict["llr"] is None else np.asarray(verdict["llr"])
    return HopVerdict(None if label is None else Gesture.from_label(label), probabilities, llr)


def sensing_terms(hops: list[dict[str, Any]]) -> dict[str, Any]:
    """Streams' changes of state, losses of usable sensing and their time, and the commands
    decided from a window whose newest sample was older than ``STALE_AFTER_S`` when the
    decision was made (its age from the samples' stamps on the run's clock)."""
    changes = losses = stale = 0
    lost_s = 0.0
    was_lost, last_t = False, None
    newest: dict[str, float] = {}
    for hop in hops:
        t = hop["t"]
        changes += len(hop["changes"])
        for stream, start, count, rate in hop["chunks"]:
            newest[stream] = max(newest.get(stream, -math.inf), start + (count - 1) / rate)
        lost = hop["lost"] is not None
        losses += lost and not was_lost
        if lost and last_t is not None:
            lost_s += t - last_t
        was_lost, last_t = lost, t
        verdict = hop["verdict"]
        if hop["decision"]["gesture"] is not None and verdict is not None:
            # a backend that reads no window (the oracle) has no sample to be stale
            ages = [t - newest.get(s, -math.inf) for s in verdict["streams"]]
            stale += any(age > STALE_AFTER_S for age in ages)
    return {
        "sensor_changes": changes,
        "sensing_losses": losses,
        "sensing_lost_s": round(lost_s, 3),
        "stale_commands": stale,
    }


SENSOR = "sensor"  # the command log's kind for a stream's change of state


def command_events(record: dict[str, Any]) -> list[Event]:
    """The command log's lines a record gives: the commander's own events, and each stream's
    change of state at a hop."""
    if record["kind"] == COMMAND:
        r = record
        return [Event(r["t"], r["event"], r["gesture"], r["command"], r["reason"])]
    if record["kind"] == HOP:
        return [Event(record["t"], SENSOR, "", state, text) for _, state, text in record["changes"]]
    if record["kind"] == ALERT:
        return [Event(record["t"], ALERT, "", "not understood", record["reason"])]
    return []


def command_log(records) -> list[Event]:
    """The run's command log, in order: what the commander did and what sensing told it."""
    return [e for record in records for e in command_events(record)]


def truth_of(log: RunLog) -> tuple[Segment, ...]:
    return tuple(Segment(*record["segment"]) for record in log.of(TRUTH))


def score_run(
    log: RunLog, scenario: Scenario, settings: ScoreSettings = ScoreSettings()
) -> MissionScore:
    """The score of the run ``log`` holds, on ``scenario`` (its header's, read back)."""
    header = log.header
    end = log.last(END)
    t = end["t"] if end is not None else max((r.get("t", 0.0) for r in log.records), default=0.0)
    track = Track.of(log)
    dt = header["control_dt"]
    collisions = track.events(track.collided, round(CONTACT_CHATTER_S / dt))
    breaches = track.events(track.breach, 0)
    closest = track.closest(scenario.operator.position)
    finished_at = None if end is None else end["finished_at"]
    hops = log.of(HOP)
    hop_s = header["hop_s"]
    intent_known = bool(header["intent_known"])
    labels = truth_of(log)
    gestures = deliberate_gestures(labels)
    accepted = [
        Accepted(r["t"], r["gesture"], r["command"], r["airborne"])
        for r in log.of(COMMAND)
        if r["event"] == "accepted" and r["gesture"]
    ]
    commands = command_outcomes(accepted, gestures, settings.credit_s)
    decisions = [h["decision"] for h in hops if h["decision"]["gesture"]]
    decided = [(h["t"], h["decision"]["gesture"]) for h in hops if h["decision"]["gesture"]]
    decidable = np.array([h["t"] for h in hops if h["verdict"] is not None], dtype=float)
    outcomes = gesture_outcomes(
        labels,
        decided,
        t,
        settings.credit_s,
        hop_s,
        decidable,
        [d["repeat"] for d in decisions],
    )
    goals_done = [r["goal"] for r in log.of(GOAL_DONE)]
    photos = log.of(PHOTO)
    route = [*_route(scenario)]
    start = tuple(track.positions[0]) if track.positions else (0.0, 0.0, 0.0)
    shortest = shortest_path(start, route)
    travelled = path_length(track.positions)
    success = (
        finished_at is not None
        and collisions <= scenario.success.max_collisions
        and breaches <= scenario.success.max_geofence_breaches
        and closest >= scenario.success.min_operator_distance
    )
    intent = {
        "unintended_commands": commands.unintended,
        "recognition_accuracy": commands.accuracy,
        "mean_latency_from_onset_s": commands.mean_latency_from_onset,
        "gestures_performed": outcomes.performed,
        "gestures_accepted_intended": outcomes.accepted_intended,
        "gestures_accepted_other": outcomes.accepted_other,
        "gestures_corrected": outcomes.corrected,
        "gestures_missed": outcomes.missed,
        "misreadings": outcomes.misreadings,
        "recall": outcomes.recall,
        "false_activations": outcomes.false_activations,
        "null_time_s": 60.0 * outcomes.null_minutes,
        "false_activations_per_null_minute": outcomes.false_activations_per_null_minute,
        "false_activations_per_null_hour": outcomes.false_activations_per_null_hour,
        "median_latency_from_end_s": outcomes.median_latency_from_end,
        "p95_latency_from_end_s": outcomes.p95_latency_from_end,
        "levenshtein_accuracy": outcomes.levenshtein_accuracy,
        "command_edit_distance": outcomes.edit_distance,
        "latencies_from_end_s": outcomes.latencies_from_end,
        "airborne_disarm_attempts": commands.safety("airborne_disarm_attempt"),
        "unintended_brake_releases": commands.safety("unintended_brake_release"),
        "duplicate_acceptances": commands.duplicates,
        "late_acceptances": commands.late,
    }
    assert set(intent) == set(INTENT_TERMS), "every intent term is computed here"
    if not intent_known:
        intent = dict.fromkeys(intent)
    enrolment = log.last(ENROLMENT)
    understanding = _understanding(log) if intent_known else None
    alerts = log.of(ALERT)
    score = MissionScore(
        scenario=scenario.name,
        recognizer=header["recognizer"]["choice"],
        rule=header["options"]["rule"],
        seed=header["seed"],
        success=bool(success),
        goals_completed=len(goals_done),
        goals_total=len(scenario.mission.waypoints) + len(scenario.mission.photo_targets),
        time_to_complete_s=finished_at,
        path_length_m=travelled,
        path_length_ratio=travelled / shortest if shortest > 0 else None,
        collisions=collisions,
        geofence_breaches=breaches,
        closest_operator_distance_m=closest,
        photos_taken=len(photos),
        photos_on_target=sum(1 for p in photos if p["on_target"]),
        commands_accepted=len(accepted),
        pending_goal=None if end is None else end["pending_goal"],
        sim_time_s=t,
        wall_time_s=0.0 if end is None else end["wall_s"],
        enrolment_s=0.0 if enrolment is None else enrolment["s"],
        enrolment_adapted=None if enrolment is None else enrolment["adapted"],
        alerts=len(alerts),
        first_alert_s=alerts[0]["t"] if alerts else None,
        diagnosed_not_understood=None if understanding is None else len(understanding),
        suspected_cause=understanding[0].suspect if understanding else None,
        faults=header["options"]["faults"],
        intent_known=intent_known,
        not_measured=() if intent_known else (*INTENT_TERMS, "diagnosed_not_understood"),
        credit_s=settings.credit_s,
        commit=header["code"]["id"],
        **sensing_terms(hops),
        **intent,
    )
    if success and not safety_violations(score):
        return score
    reason = failure_reason(score, scenario.success, scenario.time_limit_s)
    # when it failed: at its first safety event, else where it ended
    failed_at = min((t for t, _ in commands.safety_events), default=t)
    return replace(score, success=False, failure_reason=reason, failed_at_s=failed_at)


def _route(scenario: Scenario) -> list[tuple[float, float, float]]:
    from simgesture.missions.progress import route_of

    return route_of(scenario)


def _understanding(log: RunLog) -> list:
    """The "not understood" diagnostic over the run, fed in the log's order: each hop with the
    operator's labels known by then (it reads the truth: a diagnostic of the score)."""
    monitor = UnderstandingMonitor(tuple(log.header["recognizer"]["streams"]))
    known: list[Segment] = []
    for record in log.records:
        if record["kind"] == TRUTH:
            known.append(Segment(*record["segment"]))
        elif record["kind"] == HOP:
            monitor.update(record["t"], hop_verdict(record), tuple(known))
    return monitor.suspicions
