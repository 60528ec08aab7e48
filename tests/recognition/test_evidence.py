"""The evidence rule: accumulated fused scores with a leak, a reset after each decision, and
the same decisions hop by hop as replayed over a whole session."""

import dataclasses

import numpy as np
import pytest

from simgesture.missions.recognizers import RecognizerSpec, decision_settings
from simgesture.recognition.decisions.evidence import EvidenceRule, evidence_decisions, increments
from simgesture.recognition.decisions.online import ModelBackend, OnlineRecognizer, OracleBackend
from simgesture.recognition.decisions.operating_points import (
    Targets,
    points_key,
    select_operating_points,
)
from simgesture.recognition.decisions.replay import loop_counts, with_margins
from simgesture.recognition.decisions.rules import DecisionSettings, WindowVerdict
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.vocabulary import CLASS_NAMES, GESTURES
from tests.recognition.test_model import make_recognizer
from tests.recognition.test_operating_points import CLASSES, HOP, session

N = len(GESTURES)
A, B = 3, 7


def leading(cls: int, lead: float) -> np.ndarray:
    scores = np.zeros(N)
    scores[cls] = lead
    return scores


def run_rule(settings: DecisionSettings, rows: list[np.ndarray]) -> list[tuple[float, int]]:
    rule = EvidenceRule(settings)
    decided = []
    for hop, scores in enumerate(rows):
        p = np.exp(scores - scores.max())
        decision = rule.decide(WindowVerdict(hop * HOP, scores, p / p.sum()), hop * HOP)
        if decision.gesture is not None:
            decided.append((hop, int(decision.gesture)))
    return decided


def evidence(
    margin: float, half_life_s: float = 100.0, refractory_s: float = 0.0
) -> DecisionSettings:
    return DecisionSettings(
        rule="evidence",
        min_margin=margin,
        half_life_s=half_life_s,
        refractory_s=refractory_s,
        evidence_cap=4.0,
    )


def test_a_window_adds_its_scores_against_its_top_capped():
    added = increments(np.array([[1.0, 9.0, 8.0], [0.0, 0.0, 0.0]]), cap=4.0)
    assert added.tolist() == [[-4.0, 0.0, -1.0], [0.0, 0.0, 0.0]]


def test_a_consistent_weak_lead_beats_one_noisy_strong_window():
    rows = [leading(B, 12.0)] + [leading(A, 1.5)] * 6
    decided = run_rule(evidence(5.0), rows)
    # B's one window adds only the cap (4 < 5); A needs 4 + 5 = 9 of lead: 6 windows of 1.5
    assert decided == [(6, A)]
    assert run_rule(evidence(5.0), [leading(B, 12.0)] * 2) == [(1, B)]  # B sustained wins


def test_the_leak_forgets_evidence_spread_too_thin():
    rows = [leading(A, 3.0) if hop % 4 == 0 else np.zeros(N) for hop in range(40)]
    assert run_rule(evidence(5.0, half_life_s=100.0), rows)[:1] == [(4, A)]
    # halved every hop: 3 + 3/16 + ... never reaches 5
    assert run_rule(evidence(5.0, half_life_s=HOP), rows) == []


def test_the_evidence_resets_after_each_decision():
    decided = run_rule(evidence(5.0), [leading(A, 2.0)] * 9)
    assert decided == [(2, A), (5, A), (8, A)]  # 3 windows of 2 each time, from zero


def test_refractory_period():
    rule = EvidenceRule(evidence(3.0, refractory_s=0.5))
    rows = [leading(A, 4.0)] * 9 + [leading(B, 4.0)] * 2 + [leading(A, 4.0)] * 3
    decisions = [
        rule.decide(WindowVerdict(h * HOP, s, np.full(N, 1 / N)), h * HOP)
        for h, s in enumerate(rows)
    ]
    accepted = [(d.time, int(d.gesture)) for d in decisions if d.gesture]
    assert accepted == [(0.0, A), (0.5, A), (1.0, A), (1.5, A), (2.0, A), (2.5, B), (3.0, A)]
    assert decisions[1].reason == "refractory"


def test_the_replay_decides_exactly_as_the_rule_hop_by_hop():
    rng = np.random.default_rng(3)
    decided = 0
    for _ in range(20):
        rows = rng.normal(0.0, 2.0, (300, N))
        rows[:, rng.integers(N)] += rng.uniform(0.0, 2.0)  # a class favoured throughout
        margins = tuple(rng.uniform(3.0, 12.0, N))
        settings = DecisionSettings(
            rule="evidence",
            min_margin=0.0,
            class_margins=margins,
            half_life_s=rng.uniform(0.3, 3.0),
            refractory_s=float(rng.choice([0.0, 1.5])),
            evidence_cap=rng.uniform(2.0, 8.0),
        )
        times, classes = evidence_decisions(
            np.arange(300) * HOP, rows, settings, horizon=int(rng.integers(1, 80))
        )
        online = run_rule(settings, list(rows))
        assert [(round(t / HOP), c) for t, c in zip(times, classes, strict=True)] == online
        decided += len(online)
    assert decided > 100  # the comparison saw decisions, not just silence


def test_the_oracle_runs_under_the_evidence_rule():
    recognizer = OnlineRecognizer(
        OracleBackend(lambda t: (GESTURES[A], 0) if t >= 1.0 else None), evidence(2.0)
    )
    decided = [d for h in range(16) if (d := recognizer.update(h * HOP, [])).gesture]
    assert decided and decided[0].time == 2.0 and int(decided[0].gesture) == A


def test_evidence_separates_sustained_gestures_from_strong_single_windows():
    # A's gestures lead by 2 for 3 s; impostors put A on top by 6 in one window. No window
    # threshold separates them; accumulated over hops they separate with no recall lost.
    gestures = [(0, 20.0 + 30 * i, 23.0 + 30 * i, 2.0) for i in range(8)]
    impostors = [(0, 35.0 + 30 * i, 6.0) for i in range(8)]
    sessions = [session(gestures, impostors, length_s=260.0)]
    ordinary = Targets(dangerous=frozenset(), unwanted_per_min=100.0)
    rule = DecisionSettings(rule="evidence", half_life_s=1.0, refractory_s=1.5)
    points = select_operating_points(sessions, CLASSES, rule, ordinary)
    a = points.points["A"]
    assert a.recall == 1.0 and a.unwanted_per_min == 0.0 and a.margin > 4.0
    window = select_operating_points(
        sessions, CLASSES, DecisionSettings(agreement=(1, 1), refractory_s=1.5), ordinary
    )
    assert window.points["A"].unwanted_per_min > 0.0  # the agreement rule cannot avoid impostors
    counts = loop_counts(sessions, with_margins(rule, points.margins))
    assert counts.hits[0] == 8 and counts.false_activations[0] == 0


def test_a_checkpoint_brings_its_evidence_points_and_their_leak(tmp_path):
    recognizer = make_recognizer(CLASS_NAMES)  # the loop decides the vocabulary's gestures
    classes = recognizer.classes
    chosen = DecisionSettings(rule="evidence", half_life_s=2.5, evidence_cap=6.0)
    info = {
        "classes": {c: {"margin": 7.0 + i} for i, c in enumerate(classes)},
        "rule": {"rule": "evidence", "half_life_s": 2.5, "evidence_cap": 6.0},
    }
    recognizer.info = {points_key("evidence"): info}
    loaded = Recognizer.load(recognizer.save(tmp_path / "checkpoint.pt"))
    settings = decision_settings(RecognizerSpec(rule="evidence"), ModelBackend(loaded))
    assert settings.rule == "evidence" and settings.half_life_s == chosen.half_life_s
    assert settings.evidence_cap == 6.0
    assert settings.class_margins == tuple(7.0 + i for i in range(len(classes)))
    agreement = decision_settings(RecognizerSpec(), ModelBackend(loaded), rule="agreement")
    assert agreement.rule == "agreement" and agreement.class_margins is None
    del loaded.info[points_key("evidence")]
    with pytest.raises(ValueError, match="no operating points for the evidence rule"):
        decision_settings(RecognizerSpec(rule="evidence"), ModelBackend(loaded))


def test_settings_refuse_an_unknown_rule():
    with pytest.raises(ValueError, match="decision rule must be one of agreement, evidence"):
        DecisionSettings(rule="vote")


def test_with_a_null_hypothesis_a_long_weak_lead_is_rest_not_a_gesture():
    rest = [leading(A, 3.0)] * 40  # a rest pose that always favours A a little
    plain = evidence(8.0, half_life_s=1.0)
    assert run_rule(plain, rest)  # without Null, A's lead piles up
    null = dataclasses.replace(plain, null_margins=(4.0,) * N)
    assert run_rule(null, rest) == []  # each window falls short of A's Null margin
    gesture = [leading(A, 3.0)] * 10 + [leading(A, 7.0)] * 6  # 3 above the Null margin
    assert run_rule(null, gesture) == [(14, A)]  # Null's lead of 4 per window, then A's
    times, classes = evidence_decisions(np.arange(16) * HOP, np.array(gesture), null)
    assert times.tolist() == [14 * HOP] and classes.tolist() == [A]
