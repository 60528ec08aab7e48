"""Null rejection calibrated per class on held-out impostor windows."""

import numpy as np
import pytest

from simgesture.recognition.calibration import fused_margins, rejection_margins
from simgesture.recognition.windows import NULL, Windows
from tests.recognition.test_model import MIXED, make_recognizer


def windows_of(n, touches=None, seed=0):
    rng = np.random.default_rng(seed)
    inputs = {s.stream_id: rng.normal(size=(n, s.length, s.channels)).astype(np.float32)
              for s in MIXED}
    return Windows(inputs, np.zeros(n, dtype=np.int64), np.full(n, NULL, dtype=np.int8),
                   np.full(n, "P01"), np.full(n, "S1"), np.arange(n, dtype=float), 3.0,
                   touches)


def test_thresholds_are_quantiles_of_impostor_margins_only():
    recognizer = make_recognizer()
    probe = windows_of(60)
    top, margins = fused_margins(recognizer, probe)
    classes = len(recognizer.classes)
    touches = np.zeros((60, classes), dtype=bool)
    touches[:20, :] = True  # the first 20 overlap every class: never impostors
    calibrated = rejection_margins(recognizer, windows_of(60, touches), quantile=0.9,
                                   min_impostors=5)
    impostor = np.arange(60) >= 20
    pooled = np.quantile(margins[impostor], 0.9)
    for index, name in enumerate(recognizer.classes):
        own = margins[impostor & (top == index)]
        expected = np.quantile(own, 0.9) if len(own) >= 5 else pooled
        assert calibrated[name] == pytest.approx(expected)


def test_windows_that_show_the_predicted_class_are_not_impostors():
    recognizer = make_recognizer()
    touches = np.ones((10, len(recognizer.classes)), dtype=bool)
    assert rejection_margins(recognizer, windows_of(10, touches)) is None


def test_calibration_needs_overlap_information():
    with pytest.raises(ValueError, match="overlap"):
        rejection_margins(make_recognizer(), windows_of(5))
