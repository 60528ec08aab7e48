"""Null rejection calibrated per class on held-out impostor windows."""

import numpy as np
import pytest

from simgesture.recognition.calibration import fused_margins, rejection_margins
from simgesture.recognition.windows import NULL, Windows
from tests.recognition.test_model import MIXED, make_recognizer


def windows_of(n, touches=None, seed=0):
    rng = np.random.default_rng(seed)
    inputs = {
        s.stream_id: rng.normal(size=(n, s.length, s.channels)).astype(np.float32) for s in MIXED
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


def test_thresholds_are_quantiles_of_each_class_impostor_margins():
    recognizer = make_recognizer()
    top, margins = fused_margins(recognizer, windows_of(60))
    touches = np.zeros((60, len(recognizer.classes)), dtype=bool)
    touches[:20, :] = True  # the first 20 overlap every class: never impostors
    impostor = np.arange(60) >= 20
    for quantile in (1.0, 0.9):
        calibrated = rejection_margins(recognizer, windows_of(60, touches), quantile)
        for index, name in enumerate(recognizer.classes):
            own = margins[impostor & (top == index)]
            expected = np.quantile(own, quantile) if len(own) else 0.0
            assert calibrated[name] == pytest.approx(expected)
    never = np.ones(len(recognizer.classes), dtype=bool)
    never[np.unique(top[impostor])] = False
    if never.any():  # a class no impostor imitated has no threshold of its own
        assert (
            rejection_margins(recognizer, windows_of(60, touches))[
                recognizer.classes[int(np.flatnonzero(never)[0])]
            ]
            == 0.0
        )
    strictest = rejection_margins(recognizer, windows_of(60, touches))
    assert all(
        (margins[impostor & (top == i)] <= strictest[n]).all()
        for i, n in enumerate(recognizer.classes)
    )  # no impostor would pass


def test_windows_that_show_the_predicted_class_are_not_impostors():
    recognizer = make_recognizer()
    touches = np.ones((10, len(recognizer.classes)), dtype=bool)
    assert rejection_margins(recognizer, windows_of(10, touches)) is None


def test_calibration_needs_overlap_information():
    with pytest.raises(ValueError, match="overlap"):
        rejection_margins(make_recognizer(), windows_of(5))
