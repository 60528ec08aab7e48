"""The streaming decision rule and the oracle and confusion backends."""

import numpy as np
import pytest

from simgesture.recognition.decisions.online import ConfusionBackend, OracleBackend
from simgesture.recognition.decisions.rules import AgreementRule, DecisionSettings, WindowVerdict
from simgesture.vocabulary import GESTURES, Gesture


def verdict(t, index, strength=8.0):
    scores = np.zeros(len(GESTURES))
    if index is not None:
        scores[index] = strength
    p = np.exp(scores - scores.max())
    return WindowVerdict(t, scores, p / p.sum())


def run(rule, labels, hop=0.25, strength=8.0):
    return [rule.decide(verdict(i * hop, g, strength), i * hop) for i, g in enumerate(labels)]


def test_k_of_n_agreement_before_a_decision_and_null_rejection():
    rule = AgreementRule(DecisionSettings(agreement=(3, 4), refractory_s=10.0))
    decisions = run(rule, [5, 5, 7, 5, 5])
    assert [d.gesture for d in decisions[:3]] == [None, None, None]
    assert decisions[3].gesture is GESTURES[5]  # third agreeing window of the last four
    weak = AgreementRule().decide(verdict(0.0, 5, strength=0.5), 0.0)
    assert weak.gesture is None and "rejected as Null" in weak.reason


def test_refractory_period():
    rule = AgreementRule(DecisionSettings(agreement=(1, 1), refractory_s=1.0))
    decisions = run(rule, [3] * 9 + [None] * 4 + [3])
    accepted = [d.time for d in decisions if d.gesture is not None]
    assert accepted == [0.0, 1.0, 2.0, 3.25]  # whether one repeats is decisions.instances'
    assert decisions[1].reason == "refractory"


def test_small_margin_is_rejected_even_with_high_probability():
    scores = np.zeros(len(GESTURES))
    scores[[2, 9]] = [9.0, 8.5]
    p = np.exp(scores - scores.max())
    decision = AgreementRule().decide(WindowVerdict(0.0, scores, p / p.sum()), 0.0)
    assert decision.gesture is None


def test_per_class_margins_reject_a_weak_class_and_accept_a_strong_one():
    margins = tuple(7.0 if i == 0 else 3.0 for i in range(len(GESTURES)))  # Brake: strict
    settings = DecisionSettings(min_margin=2.0, class_margins=margins, agreement=(1, 1))
    assert AgreementRule(settings).decide(verdict(0.0, 0, strength=6.0), 0.0).gesture is None
    assert (
        AgreementRule(settings).decide(verdict(0.0, 10, strength=6.0), 0.0).gesture is GESTURES[10]
    )
    floor = DecisionSettings(min_margin=5.0, class_margins=margins, agreement=(1, 1))
    assert AgreementRule(floor).decide(verdict(0.0, 10, strength=4.0), 0.0).gesture is None


def intended_schedule(t):
    """Straight from 1 to 5 s (instance 0), Up from 6 to 9 s (instance 1)."""
    if 1.0 <= t < 5.0:
        return Gesture.STRAIGHT, 0
    if 6.0 <= t < 9.0:
        return Gesture.UP, 1
    return None


def test_oracle_reports_the_intended_gesture_after_its_delay():
    oracle = OracleBackend(intended_schedule, delay_s=1.0)
    assert oracle.verdict(1.5).scores.max() == 0  # not yet
    assert oracle.verdict(2.5).top == int(Gesture.STRAIGHT)
    assert oracle.verdict(7.5).top == int(Gesture.UP)


def test_uniform_confusion_hits_its_accuracy_and_holds_errors_for_a_whole_gesture():
    rng = np.random.default_rng(0)
    correct = 0
    for instance in range(2000):
        backend = ConfusionBackend.uniform(lambda t, i=instance: (Gesture.BRAKE, i), 0.7, rng)
        first = backend.verdict(2.0).top
        assert all(backend.verdict(t).top == first for t in (2.25, 2.5, 3.0))  # persists
        correct += first == int(Gesture.BRAKE)
    assert correct / 2000 == pytest.approx(0.7, abs=0.03)


def test_confusion_matrix_file_is_validated(tmp_path):
    bad = tmp_path / "confusion.csv"
    bad.write_text("true \\ predicted,A,B\nA,1,0\nB,0,1\n")
    with pytest.raises(ValueError, match="20-class"):
        ConfusionBackend.from_csv(bad, intended_schedule, np.random.default_rng(0))
    with pytest.raises(FileNotFoundError):
        ConfusionBackend.from_csv(
            tmp_path / "none.csv", intended_schedule, np.random.default_rng(0)
        )
