"""Replaying the decision rule over hop scores, and choosing operating points for the loop."""

import numpy as np
import pytest

from simgesture.missions.recognizers import RecognizerSpec, decision_settings
from simgesture.recognition.decisions.online import DecisionSettings, ModelBackend
from simgesture.recognition.decisions.operating_points import (
    Targets,
    choose,
    select_operating_points,
    stored_margins,
)
from simgesture.recognition.decisions.replay import (
    HopScores,
    count,
    loop_counts,
    replay,
    with_margins,
)
from simgesture.recognition.evaluation.tradeoff import run as run_tradeoff
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.vocabulary import CLASS_NAMES
from tests.recognition.test_model import make_recognizer

HOP = 0.25
CLASSES = ["A", "B", "C"]
RULE = DecisionSettings(agreement=(1, 1), refractory_s=0.0)


def session(gestures, impostors, length_s=120.0, key="P01/S1"):
    """Hop scores with known margins: during gesture (class, onset, end, margin) its class
    tops every window by ``margin``; at each impostor (class, time, margin) one window puts
    the class on top with no gesture going on; elsewhere every class scores 0."""
    times = np.arange(1, int(length_s / HOP) + 1) * HOP
    scores = np.zeros((len(times), len(CLASSES)))
    for c, onset, end, margin in gestures:
        scores[(times >= onset) & (times < end), c] = margin
    for c, t, margin in impostors:
        scores[np.argmin(np.abs(times - t)), c] = margin
    return HopScores(
        key,
        times,
        scores,
        np.zeros(len(times), bool),
        np.array([g[1] for g in gestures], float),
        np.array([g[2] for g in gestures], float),
        np.array([g[0] for g in gestures], int),
    )


def test_replay_accepts_through_the_decision_rule():
    hops = session([(0, 10.0, 13.0, 5.0)], [(1, 50.0, 5.0)])
    times, classes = replay(
        hops, with_margins(DecisionSettings(refractory_s=10.0), [4.0, 4.0, 4.0])
    )
    # 3 of 4 agreeing windows: the third gesture window; Null windows (all zeros) rejected;
    # the single impostor window never gathers agreement
    assert times.tolist() == [10.5] and classes.tolist() == [0]
    none, _ = replay(hops, with_margins(RULE, [6.0, 6.0, 6.0]))
    assert len(none) == 0


def test_recall_credits_a_decision_up_to_two_seconds_after_the_gesture():
    hops = session([(0, 10.0, 13.0, 5.0)], [])
    late = count(hops, np.array([14.5]), np.array([0]), 3)
    too_late = count(hops, np.array([16.0]), np.array([0]), 3)
    assert late.hits[0] == 1 and late.false_activations.sum() == 0
    assert too_late.hits[0] == 0 and too_late.false_activations[0] == 1  # a false activation


def test_wrong_class_decisions_are_misreadings_and_null_ones_false_activations():
    hops = session([(0, 10.0, 13.0, 5.0)], [], length_s=70.0)
    counts = count(hops, np.array([11.0, 40.0]), np.array([1, 2]), 3)
    assert counts.misreadings.tolist() == [0, 1, 0]
    assert counts.false_activations.tolist() == [0, 0, 1]
    # Null time: every hop outside [10, 13 + 2] s, the credited tail left out
    assert counts.null_minutes == pytest.approx((70.0 - 5.25) / 60.0)
    assert counts.fa_per_min[2] == pytest.approx(1 / counts.null_minutes)
    assert counts.fa_per_min[1] == 0 and counts.unwanted_per_min[1] == counts.fa_per_min[2]


def test_excluded_hops_count_for_nothing():
    hops = session([(0, 10.0, 13.0, 5.0)], [], length_s=70.0)
    excluded = hops.excluded.copy()
    excluded[hops.times > 60.0] = True
    hops = HopScores(
        hops.key, hops.times, hops.scores, excluded, hops.onsets, hops.ends, hops.classes
    )
    counts = count(hops, np.array([65.0]), np.array([2]), 3)
    assert counts.false_activations.sum() == 0
    assert counts.null_minutes == pytest.approx((60.0 - 5.25) / 60.0)


def test_choose_prefers_fewest_false_activations_then_the_middle_of_the_tie():
    margins = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    recall = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    fa = np.array([3.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert choose(margins, recall, fa, 0.95, None) == 3  # middle of 2..4
    # the target out of reach: the most recall, hard budget or not
    assert choose(margins, recall * 0.5, fa, 0.95, None) == 3
    assert choose(margins, recall, fa, 0.95, 0.0) == 3
    assert choose(margins, np.array([1.0, 1.0, 0.4, 0.2, 0.0, 0.0]), fa, 0.95, 0.5) == 2


def noisy_sessions():
    """A: gestures at margin 5, impostors at margin 1.5 (separable, the cut lies
    between). B: gestures at margin 4, impostors at margins 3 and 5 (the cut between them
    loses no recall). C: gestures at margin 2, and impostors also at margin 2.5 and 3 — the
    target recall costs false activations."""
    gestures, impostors = [], []
    for i in range(8):
        base = 20.0 + 60.0 * i
        gestures += [
            (0, base, base + 3.0, 5.0),
            (1, base + 15.0, base + 18.0, 4.0),
            (2, base + 30.0, base + 33.0, 2.0),
        ]
        impostors += [
            (0, base + 45.0, 1.5),
            (1, base + 48.0, 3.0),
            (2, base + 52.0, 3.0),
            (2, base + 55.0, 2.5),
        ]
    impostors += [(1, 530.0, 5.0)]  # above B's gestures: B cannot avoid this one
    return [session(gestures, impostors, length_s=540.0)]


def test_selection_on_scores_with_a_known_answer():
    sessions = noisy_sessions()
    ordinary = Targets(dangerous=frozenset(), unwanted_per_min=100.0)
    points = select_operating_points(sessions, CLASSES, RULE, ordinary)
    a, b, c = (points.points[k] for k in CLASSES)
    assert 1.5 < a.margin < 5.0 and a.recall == 1.0 and a.unwanted_per_min == 0.0
    assert a.status == "met"
    assert 3.0 < b.margin < 4.0 and b.recall == 1.0  # the impostor at 5 stays
    assert b.unwanted_per_min == pytest.approx(1 / points.null_minutes)
    assert c.margin < 2.0 and c.recall == 1.0  # recall first: false activations accepted
    assert c.unwanted_per_min == pytest.approx(16 / points.null_minutes)


def test_dangerous_classes_get_the_stricter_budget_and_give_up_recall():
    sessions = noisy_sessions()
    targets = Targets(dangerous=frozenset({"C"}), unwanted_per_min=100.0, dangerous_share=0.01)
    budgets = targets.budgets(CLASSES)
    assert budgets.sum() == pytest.approx(100.0)
    assert budgets[2] == pytest.approx(0.01 * budgets[0])
    points = select_operating_points(sessions, CLASSES, RULE, targets)
    c = points.points["C"]
    assert c.dangerous and c.margin > 3.0 and c.recall == 0.0 and c.unwanted_per_min == 0.0
    assert c.status == "recall below target"
    assert points.points["A"].status == "met"


def test_the_total_budget_makes_an_ordinary_class_give_way():
    sessions = noisy_sessions()
    loose = select_operating_points(
        sessions, CLASSES, RULE, Targets(dangerous=frozenset(), unwanted_per_min=100.0)
    )
    assert loose.unwanted_per_min > 1.5
    tight = select_operating_points(
        sessions, CLASSES, RULE, Targets(dangerous=frozenset(), unwanted_per_min=1.5)
    )
    assert tight.unwanted_per_min <= 1.5
    c = tight.points["C"]
    assert c.unwanted_per_min <= c.budget_per_min and c.recall < 0.95
    assert "recall below target" in c.status


def test_sessions_without_gestures_are_refused():
    with pytest.raises(ValueError, match="no gesture"):
        loop_counts([session([], [(0, 5.0, 3.0)])], RULE)


def test_operating_points_round_trip_through_a_checkpoint_into_the_loop(tmp_path):
    recognizer = make_recognizer(CLASS_NAMES)  # the loop decides the vocabulary's gestures
    classes = recognizer.classes
    hops = [padded(session([(0, 10.0, 13.0, 5.0)], [], length_s=60.0), len(classes))]
    points = select_operating_points(hops, classes, RULE, fallback=[7.0] * len(classes))
    recognizer.info = {
        "rejection_margins": dict.fromkeys(classes, 9.0),
        "operating_points": points.to_info(),
    }
    path = recognizer.save(tmp_path / "checkpoint.pt")
    loaded = Recognizer.load(path)
    assert stored_margins(loaded.info, classes) == points.margins
    assert points.margins[1:] == (7.0,) * (len(classes) - 1)  # no instances: the fallback
    settings = decision_settings(RecognizerSpec(), ModelBackend(loaded))
    assert settings.class_margins == points.margins and settings.min_margin == 0.0
    del loaded.info["operating_points"]  # an older checkpoint: the Null calibration
    older = decision_settings(RecognizerSpec(), ModelBackend(loaded))
    assert older.class_margins == (9.0,) * len(classes) and older.min_margin == 2.0


def padded(hops, classes):
    return HopScores(
        hops.key,
        hops.times,
        np.pad(hops.scores, ((0, 0), (0, classes - 3))),
        hops.excluded,
        hops.onsets,
        hops.ends,
        hops.classes,
    )


def test_tradeoff_report_chooses_on_the_selection_and_evaluates_the_rest(tmp_path):
    recognizer = make_recognizer()
    n = len(recognizer.classes)
    hops = {
        key: padded(
            session(
                [(0, 10.0, 13.0, 5.0), (1, 30.0, 33.0, 4.0)],
                [(1, 50.0, 3.5)],
                length_s=60.0,
                key=key,
            ),
            n,
        )
        for key in ("P01/S1", "P02/S1")
    }
    report = run_tradeoff(recognizer, hops, ["P01/S1"], tmp_path, RULE, Targets())
    assert report["held_out_sessions"] == ["P02/S1"]
    assert report["today"]["selection"]["recall"] == 1.0  # both gestures pass the floor of 2
    assert report["today"]["held_out"]["fa_per_min"] > 0  # and so does the impostor
    assert report["chosen"]["held_out"] == {
        **report["chosen"]["held_out"],
        "recall": 1.0,
        "fa_per_min": 0.0,
        "unwanted_per_min": 0.0,
    }
    assert (tmp_path / "tradeoff.png").read_bytes()[:4] == b"\x89PNG"
    assert "c1" in report["table"] and (tmp_path / "operating_points.json").is_file()


def test_a_class_never_decided_keeps_its_fallback_margin():
    # C's gestures never pass the probability threshold: no threshold tells anything
    hops = [session([(0, 10.0, 13.0, 5.0), (2, 30.0, 33.0, 0.5)], [], length_s=60.0)]
    points = select_operating_points(hops, CLASSES, RULE, fallback=[7.0, 7.0, 7.0])
    assert points.points["C"].margin == 7.0 and points.points["C"].recall == 0.0
    assert points.points["A"].margin < 5.0
