"""Segment-level decisions: which windows belong to a segment, vote against summed evidence."""

import numpy as np
import pytest

from simgesture.recognition.data.segments import (
    NO_SEGMENT,
    SegmentDecisions,
    SegmentTable,
    assign_windows,
    decide,
    segment_metrics,
)
from simgesture.recognition.data.windows import GESTURE, NULL, SYNC

A, B, C = 0, 1, 2


def logp(*rows):
    """Scores that are already log-probabilities (rows of probabilities over A, B, C)."""
    return np.log(np.array(rows, dtype=float))


def test_evidence_overrules_a_two_to_one_vote():
    # Two windows lean weakly to A, one is sure of B: the vote says A, the evidence B.
    scores = logp([0.4, 0.35, 0.25], [0.4, 0.35, 0.25], [0.01, 0.98, 0.01])
    d = decide(scores, np.zeros(3, int))
    assert d.vote.tolist() == [A] and d.evidence.tolist() == [B]
    total = scores.sum(axis=0)
    assert d.margin[0] == pytest.approx(total[B] - total[A])
    assert d.windows.tolist() == [3]


def test_a_tied_vote_goes_to_the_tied_class_with_more_summed_log_probability():
    # One vote each for A and B; C gets none but has the most evidence, so cannot win the vote.
    scores = logp([0.45, 0.10, 0.45 - 1e-3], [0.10, 0.46, 0.44])
    d = decide(scores, np.zeros(2, int))
    assert d.evidence.tolist() == [C]
    assert d.vote.tolist() == [B]  # log 0.10 + log 0.46 > log 0.45 + log 0.10
    swapped = decide(scores[::-1], np.zeros(2, int))
    assert swapped.vote.tolist() == [B]  # window order does not matter


def test_windows_outside_any_segment_are_ignored_and_segments_decided_apart():
    scores = logp([0.9, 0.05, 0.05], [0.05, 0.05, 0.9], [0.05, 0.9, 0.05], [0.9, 0.05, 0.05])
    segment = np.array([3, NO_SEGMENT, 1, 3])
    d = decide(scores, segment)
    assert d.segments.tolist() == [1, 3]
    assert d.vote.tolist() == [B, A] and d.evidence.tolist() == [B, A]
    assert d.windows.tolist() == [1, 2]


def test_evidence_is_on_log_softmax_of_raw_fused_scores():
    # Unnormalised scores (LLR sums): a constant per window must not change the decision.
    raw = np.array([[5.0, 4.0, 0.0], [-3.0, 0.0, -3.0]])
    shifted = raw + np.array([[100.0], [-50.0]])
    a, b = decide(raw, np.zeros(2, int)), decide(shifted, np.zeros(2, int))
    assert a.evidence.tolist() == b.evidence.tolist() == [B]
    assert a.margin[0] == pytest.approx(b.margin[0])


def test_a_window_belongs_to_the_segment_of_its_own_label_it_overlaps_most():
    seg_starts, seg_ends = np.array([0.0, 2.5, 4.0]), np.array([2.5, 4.0, 7.0])
    seg_labels = np.array([A, A, B])
    starts = np.array([0.0, 1.0, 2.0, 3.0, 3.0, 3.0])
    labels = np.array([A, A, A, B, 3, A])
    kinds = np.array([GESTURE, GESTURE, GESTURE, GESTURE, NULL, SYNC])
    index = assign_windows(starts, 3.0, labels, kinds == GESTURE, seg_starts, seg_ends, seg_labels)
    # [2, 5) overlaps A#0 by 0.5 and A#1 by 1.5; [3, 6) labelled B goes to B#2, not to A#1.
    assert index.tolist() == [0, 0, 1, 2, NO_SEGMENT, NO_SEGMENT]


def test_a_gesture_window_without_a_segment_of_its_label_belongs_to_none():
    index = assign_windows(
        np.array([0.0]),
        1.0,
        np.array([C]),
        np.array([True]),
        np.array([0.0]),
        np.array([1.0]),
        np.array([A]),
    )
    assert index.tolist() == [NO_SEGMENT]


def test_segment_metrics_of_both_rules_and_the_count():
    table = SegmentTable(np.array(["P/S"] * 3), np.zeros(3), np.ones(3), np.array([A, B, B]))
    d = SegmentDecisions(
        np.array([0, 1]), np.array([A, A]), np.array([A, B]), np.array([1.0, 2.0]), np.array([2, 2])
    )
    m = segment_metrics(table, d, 3)
    assert m["segments"] == 2 and m["segments_without_windows"] == 1
    assert m["segment_vote_accuracy"] == pytest.approx(0.5)
    assert m["segment_evidence_accuracy"] == 1.0 and m["segment_evidence_macro_f1"] == 1.0
    assert m["segment_vote_macro_f1"] == pytest.approx((2 / 3 + 0) / 2)
