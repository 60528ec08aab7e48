"""Score terms that are not covered by whole missions."""

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from simgesture.missions.episode import run_scenario
from simgesture.missions.gesture_outcomes import gesture_outcomes, levenshtein
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.missions.scoring import EventCounter
from simgesture.streams.types import Segment
from simgesture.vocabulary import NULL_LABEL


def count(flags, merge_within=0):
    counter = EventCounter(merge_within)
    for flag in flags:
        counter.update(flag)
    return counter.count


def test_an_event_counts_once_however_long_it_lasts():
    assert count([0, 1, 1, 1, 0, 0, 1, 0]) == 2
    assert count([1, 1, 0]) == 1 and count([0, 0]) == 0


def test_contact_chatter_within_the_merge_window_is_one_collision():
    chatter = [1, 0, 1, 0, 0, 1]  # gaps of 1 and 2 steps
    assert count(chatter, merge_within=0) == 3
    assert count(chatter, merge_within=2) == 1
    assert count([1, 0, 0, 0, 1], merge_within=2) == 2  # a 3-step gap is a new collision


# -- deliberate gestures against the recogniser's decisions ---------------------------------


def trace(*segments):
    """Segments as (start, end, label), Null idle between them as the source writes it."""
    labels, reached = [], 0.0
    for start, end, label in segments:
        if start > reached:
            labels.append(Segment(reached, start, NULL_LABEL))
        labels.append(Segment(start, end, label))
        reached = end
    return labels


LABELS = trace((10.0, 14.0, "Straight"), (30.0, 34.0, "Stop"), (50.0, 54.0, "Up"))


def test_a_run_with_nothing_recognised_has_recall_zero_not_one():
    outcomes = gesture_outcomes(LABELS, [], end_time=60.0)
    assert outcomes.performed == outcomes.missed == 3
    assert outcomes.accepted_intended == outcomes.accepted_other == 0
    assert outcomes.recall == 0.0
    assert math.isnan(outcomes.median_latency_from_end)


def test_a_decision_up_to_two_seconds_after_the_end_counts_for_the_gesture():
    late = gesture_outcomes(LABELS, [(15.5, "Straight")], end_time=60.0)
    assert late.accepted_intended == 1 and late.false_activations == 0
    too_late = gesture_outcomes(LABELS, [(17.0, "Straight")], end_time=60.0)
    assert too_late.accepted_intended == 0 and too_late.missed == 3
    assert too_late.false_activations == 1


def test_a_double_decision_of_one_instance_counts_once():
    outcomes = gesture_outcomes(LABELS, [(12.0, "Straight"), (13.5, "Straight")], 60.0)
    assert outcomes.accepted_intended == 1 and outcomes.performed == 3
    assert outcomes.recall == 1 / 3 and outcomes.false_activations == 0


def test_a_wrong_reading_counts_even_when_the_right_one_follows():
    wrong = gesture_outcomes(LABELS, [(12.0, "Left")], 60.0)
    assert (wrong.accepted_intended, wrong.accepted_other, wrong.missed) == (0, 1, 2)
    assert wrong.misreadings == 1 and wrong.corrected == 0 and wrong.recall == 0.0
    corrected = gesture_outcomes(LABELS, [(12.0, "Left"), (13.0, "Straight")], 60.0)
    # one misreading, and the gesture still decided as intended in the end
    assert (corrected.accepted_intended, corrected.accepted_other, corrected.missed) == (0, 1, 2)
    assert corrected.misreadings == 1 and corrected.corrected == 1
    assert corrected.recall == 1 / 3 and corrected.latencies_from_end == (-1.0,)
    # right first, then wrong: a misreading too
    reversed_ = gesture_outcomes(LABELS, [(12.0, "Straight"), (13.5, "Left")], 60.0)
    assert (reversed_.accepted_other, reversed_.corrected, reversed_.misreadings) == (1, 1, 1)


def test_a_late_decision_of_the_previous_gesture_is_not_charged_to_the_next():
    labels = trace((10.0, 14.0, "Straight"), (15.0, 19.0, "Stop"))
    outcomes = gesture_outcomes(labels, [(15.5, "Straight"), (18.0, "Stop")], 30.0)
    assert outcomes.accepted_intended == 2 and outcomes.accepted_other == 0


def test_misreadings_the_commander_ignored_still_show_as_accepted_other():
    """quadrotor_inspection, seed 0, bundled model: every Straight read as Engine Start Right,
    ignored as "already started", so the one accepted command was right (accuracy 1.0)."""
    labels = trace(
        (0.0, 4.0, "Engine Start Left"),
        *[(7.0 + 6.5 * i, 12.0 + 6.5 * i, "Straight") for i in range(4)],
    )
    decisions = [
        (3.5, "Engine Start Left"),
        *[(8.25 + 6.5 * i, "Engine Start Right") for i in range(4)],
    ]
    outcomes = gesture_outcomes(labels, decisions, 40.0)
    assert (outcomes.accepted_intended, outcomes.accepted_other, outcomes.missed) == (1, 4, 0)
    assert outcomes.recall == 0.2


def test_false_activations_per_minute_and_hour_of_null():
    # 60 s run, three gestures of 4 s each with their 2 s credit: 3 x 6.25 s on the 0.25 s
    # hop grid (both ends held); the rest, 41.25 s, is Null. 2 decisions far from any gesture
    outcomes = gesture_outcomes(LABELS, [(2.0, "Brake"), (40.0, "Left"), (31.0, "Stop")], 60.0)
    assert outcomes.null_minutes == pytest.approx(41.25 / 60)
    assert outcomes.false_activations == 2
    assert outcomes.false_activations_per_null_minute == pytest.approx(2 / (41.25 / 60))
    assert outcomes.false_activations_per_null_hour == pytest.approx(2 / (41.25 / 3600))


def test_a_decision_in_the_credited_tail_is_not_null_time():
    tail = gesture_outcomes(LABELS, [(15.5, "Left")], 60.0)  # 1.5 s after Straight ended
    assert tail.false_activations == 0 and tail.misreadings == 1
    after = gesture_outcomes(LABELS, [(16.5, "Left")], 60.0)  # beyond the tail: Null
    assert after.false_activations == 1 and after.misreadings == 0
    # the tails' time is not Null time either: a 10 s gesture at 20 s of a 40 s run
    alone = gesture_outcomes(trace((20.0, 30.0, "Up")), [], 40.0)
    assert alone.null_minutes == pytest.approx((40.0 - 12.25) / 60)


def test_the_mission_score_and_the_offline_replay_credit_decisions_alike():
    from simgesture.recognition.decisions.replay import HopScores, count

    labels = trace((10.0, 14.0, "Straight"), (15.0, 19.0, "Straight"), (30.0, 34.0, "Stop"))
    decisions = [(15.5, "Straight"), (16.0, "Stop"), (20.0, "Straight"), (45.0, "Stop")]
    outcomes = gesture_outcomes(labels, decisions, 60.0)
    classes = {"Straight": 0, "Stop": 1}
    times = np.arange(1, 241) * 0.25
    hops = HopScores(
        "P/S",
        times,
        np.zeros((len(times), 2)),
        np.zeros(len(times), bool),
        np.array([10.0, 15.0, 30.0]),
        np.array([14.0, 19.0, 34.0]),
        np.array([0, 0, 1]),
    )
    counts = count(
        hops,
        np.array([t for t, _ in decisions]),
        np.array([classes[label] for _, label in decisions]),
        2,
    )
    # one decision credits one gesture: 15.5 s is about the second Straight, not both
    assert counts.hits.sum() == outcomes.accepted_intended + outcomes.corrected == 1
    assert counts.misreadings.sum() == outcomes.misreadings == 1
    assert counts.false_activations.sum() == outcomes.false_activations == 1
    assert counts.null_minutes == pytest.approx(outcomes.null_minutes)


def test_latency_percentiles_and_the_levenshtein_accuracy_of_the_command_sequence():
    decisions = [(13.0, "Straight"), (13.5, "Straight"), (35.0, "Stop"), (55.5, "Up")]
    outcomes = gesture_outcomes(LABELS, decisions, 60.0)
    assert outcomes.p95_latency_from_end == pytest.approx(np.percentile([-1.0, 1.0, 1.5], 95))
    # Straight held over two decisions is one command: the sequence is as performed
    assert outcomes.edit_distance == 0 and outcomes.levenshtein_accuracy == 1.0
    # Stop read as Left, a false Brake, Up missed: [Straight, Left, Brake] against [Straight,
    # Stop, Up] is two substitutions; one more false Brake adds an insertion
    wrong = [(12.0, "Straight"), (31.0, "Left"), (40.0, "Brake")]
    assert gesture_outcomes(LABELS, wrong, 60.0).edit_distance == 2
    worse = gesture_outcomes(LABELS, [*wrong, (42.0, "Brake")], 60.0)
    assert worse.edit_distance == 3 and worse.levenshtein_accuracy == 0.0
    assert levenshtein("kitten", "sitting") == 3 and levenshtein([], ["a", "b"]) == 2


def test_median_latency_is_from_the_end_of_each_gesture_to_its_first_decision():
    decisions = [(13.0, "Straight"), (13.5, "Straight"), (35.0, "Stop"), (55.5, "Up")]
    outcomes = gesture_outcomes(LABELS, decisions, 60.0)
    assert outcomes.latencies_from_end == (-1.0, 1.0, 1.5)
    assert outcomes.median_latency_from_end == 1.0


def test_a_gesture_cut_off_by_the_end_of_the_run_is_not_a_miss():
    outcomes = gesture_outcomes(LABELS, [], end_time=52.0)
    assert outcomes.performed == 2
    # hops outside [10, 16], [30, 36] and [50, 52]: 52 s less 3 x 6.25 s and 2.25 s
    assert outcomes.null_minutes == pytest.approx((52.0 - 12.5 - 2.25) / 60)


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="ends before it starts"):
        gesture_outcomes([Segment(5.0, 4.0, "Stop")], [], 10.0)
    with pytest.raises(ValueError, match="no command"):
        gesture_outcomes(LABELS, [(3.0, NULL_LABEL)], 10.0)
    with pytest.raises(ValueError, match=">= 0"):
        gesture_outcomes(LABELS, [], -1.0)


SHORT = Path(__file__).parents[1] / "study" / "short_quadrotor.toml"


def test_a_real_episode_writes_consistent_gesture_terms(tmp_path):
    scores = run_scenario(
        load_scenario(SHORT), RunOptions(recognizer="oracle", out=tmp_path, record=False)
    )
    saved = json.loads((tmp_path / "score.json").read_text())
    assert saved["success"] and saved["failure_reason"] is None
    assert (
        saved["gestures_performed"]
        == (
            saved["gestures_accepted_intended"]
            + saved["gestures_accepted_other"]
            + saved["gestures_missed"]
        )
        > 3
    )
    # the oracle decides every gesture as intended, about 1.5 s after its onset
    assert saved["recall"] == 1.0 and saved["gestures_missed"] == 0
    # a reactive operator gestures on and on: its run may hold no Null time at all
    assert saved["false_activations"] == 0 and saved["null_time_s"] >= 0
    assert (saved["false_activations_per_null_minute"] is None) == (saved["null_time_s"] == 0)
    assert saved["median_latency_from_end_s"] < 0 < saved["mean_latency_from_onset_s"]
    assert scores.pending_goal is None


def test_a_timed_out_episode_says_which_goal_was_pending_and_what_was_missed():
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=8.0)
    scores = run_scenario(scenario, RunOptions(recognizer="accuracy:0.0", seed=1, record=False))
    assert not scores.success and scores.pending_goal == "wp1"
    assert scores.recall == 0.0 and scores.gestures_performed >= 1
    assert scores.failure_reason.startswith("timed out at 8 s with goal wp1 pending")
    assert (
        f"{scores.gestures_missed} of {scores.gestures_performed} gestures missed"
        in scores.failure_reason
    )


def test_a_removed_success_key_is_refused_by_name(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SHORT.read_text() + "\n[success]\nrequire_all_goals = false\n")
    with pytest.raises(ValueError, match=r"success\.require_all_goals: no longer a setting"):
        load_scenario(path)
