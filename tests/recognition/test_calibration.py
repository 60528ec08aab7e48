"""Null rejection calibrated per class on held-out impostor windows."""

import numpy as np
import pytest
import torch

from simgesture.recognition.data.windows import NULL, Windows
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.recognition.training.calibration import fused_margins, rejection_margins
from tests.recognition.test_model import MIXED, make_recognizer


def windows_of(n, touches=None, seed=0, spread=0.0):
    """``n`` windows of noise; ``spread`` adds a per-window offset to every channel, so that
    windows differ enough to put different classes on top."""
    rng = np.random.default_rng(seed)
    inputs = {
        s.stream_id: (
            rng.normal(size=(n, s.length, s.channels))
            + spread * rng.normal(size=(n, 1, s.channels))
        ).astype(np.float32)
        for s in MIXED
    }
    return Windows(
        inputs,
        np.zeros(n, dtype=np.int64),
        np.full(n, NULL, dtype=np.int8),
        np.full(n, "P01"),
        np.full(n, "S1"),
        np.arange(n, dtype=float),
        3.0,
        touches,
    )


N = 80
SPREAD = 10.0


@pytest.fixture(scope="module")
def scored():
    """A seeded recogniser; per window of ``windows_of(N, spread=SPREAD)`` its top class and
    margin; and which windows overlap a performance of every class (the first 30, and the
    one with the largest margin of all): the rest are impostors of the class they top; and
    the thresholds calibrated on them."""
    torch.manual_seed(1)
    recognizer = make_recognizer()
    top, margins = fused_margins(recognizer, windows_of(N, spread=SPREAD))
    assert (top < len(recognizer.classes)).all()  # no Null class: every window tops a gesture
    shown = np.arange(N) < 30
    shown[np.argmax(margins)] = True
    return recognizer, top, margins, shown, calibrated(recognizer, touching(recognizer, shown))


def touching(recognizer, shown):
    touches = np.zeros((N, len(recognizer.classes)), dtype=bool)
    touches[shown] = True
    return touches


def calibrated(recognizer, touches, quantile=1.0):
    return rejection_margins(recognizer, windows_of(N, touches, spread=SPREAD), quantile)


def test_no_impostor_would_pass_its_class_threshold_and_none_is_stricter_than_needed(scored):
    recognizer, top, margins, shown, thresholds = scored
    imitated = np.unique(top[~shown])
    assert len(imitated) >= 3  # the data exercise several classes
    for index in imitated:
        name = recognizer.classes[index]
        own = margins[~shown & (top == index)]
        assert (own <= thresholds[name]).all(), name  # none would pass
        assert (own >= thresholds[name]).any(), name  # a lower threshold would let one pass
    # A window that overlaps the class it tops is a late or early detection, not an impostor:
    # the largest margin of all leaves its class's threshold below it.
    strongest = int(np.argmax(margins))
    assert thresholds[recognizer.classes[top[strongest]]] < margins[strongest]


def test_a_class_no_impostor_imitated_gets_the_rule_floor(scored):
    recognizer, top, _, shown, before = scored
    touches = touching(recognizer, shown)
    busiest = int(np.bincount(top[~shown]).argmax())  # the class impostors top most often
    name = recognizer.classes[busiest]
    assert before[name] > 0.0
    touches[:, busiest] = True  # now every window that tops it overlaps it
    after = calibrated(recognizer, touches)
    assert after[name] == 0.0  # no threshold of its own: the decision rule's floor applies
    never = set(range(len(recognizer.classes))) - set(top[~shown].tolist())
    assert len(never) >= 10  # most classes top no impostor at all ...
    assert all(after[recognizer.classes[i]] == 0.0 for i in never)  # ... and get the floor too
    # the classes that still have impostors keep their thresholds
    assert {c: v for c, v in after.items() if c != name} == {
        c: v for c, v in before.items() if c != name
    }
    # In the decision rule, a class with no threshold of its own needs the floor's lead; one
    # with a threshold above the floor needs its threshold.
    floor = 0.5 * min(v for v in after.values() if v > 0.0)
    rule = DecisionSettings(
        min_margin=floor, class_margins=tuple(after[c] for c in recognizer.classes)
    )
    needs = dict(zip(recognizer.classes, rule.margins(len(recognizer.classes)), strict=True))
    assert needs[name] == floor and all(needs[recognizer.classes[i]] == floor for i in never)
    assert all(needs[c] == v for c, v in after.items() if v > 0.0)


def test_a_lower_quantile_lets_that_share_of_impostors_through(scored):
    recognizer, top, margins, shown, strictest = scored
    touches = touching(recognizer, shown)
    counts = np.bincount(top[~shown], minlength=len(recognizer.classes))
    busy = np.flatnonzero(counts >= 10)
    assert len(busy) >= 2  # classes with enough impostors for a share to mean something
    for quantile in (0.9, 0.5):
        thresholds = calibrated(recognizer, touches, quantile)
        assert all(thresholds[c] <= strictest[c] for c in recognizer.classes)
        for index in busy:
            name = recognizer.classes[index]
            own = margins[~shown & (top == index)]
            # about ``quantile`` of them stay at or below it; the rest would pass
            below = np.mean(own <= thresholds[name])
            assert quantile - 1.0 / len(own) <= below < 1.0, (name, quantile, below)
            assert np.mean(own < thresholds[name]) <= quantile + 1.0 / len(own), (name, quantile)


def test_windows_that_show_the_predicted_class_are_not_impostors():
    recognizer = make_recognizer()
    touches = np.ones((10, len(recognizer.classes)), dtype=bool)
    assert rejection_margins(recognizer, windows_of(10, touches)) is None


def test_calibration_needs_overlap_information():
    with pytest.raises(ValueError, match="overlap"):
        rejection_margins(make_recognizer(), windows_of(5))
