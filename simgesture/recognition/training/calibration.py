"""Null rejection calibrated on held-out data, one threshold per class.

A classifier without a Null class never trains on Null windows, so a window is rejected when
the fused-score margin between its top two classes is small; with a Null class, Null is one
of those classes and a window it tops is no impostor of any gesture. How small depends on the
model and on the class: a window that puts class c on top while nobody performs c anywhere in
it (an *impostor* of c) is what would become a false activation. Each class's threshold is the
margin that ``quantile`` of its impostors stay below (all of them by default). Windows that
overlap a performed c and put c on top are late or early detections of a real gesture, not
impostors, so they do not inflate the threshold.
"""

from __future__ import annotations

import numpy as np

from simgesture.recognition.data.windows import Windows
from simgesture.recognition.decisions.rules import leads
from simgesture.recognition.model.checkpoint import Recognizer


def fused_margins(recognizer: Recognizer, windows: Windows) -> tuple[np.ndarray, np.ndarray]:
    """Per window: (top class, margin between the top two fused scores); Null, when the
    recogniser has it, is class ``len(classes)``."""
    return leads(recognizer.classify(windows.inputs).with_null().numpy())


def rejection_margins(
    recognizer: Recognizer, windows: Windows, quantile: float = 1.0
) -> dict[str, float] | None:
    """Class name → margin threshold; None when the windows hold no impostor at all.

    With the default ``quantile`` of 1 a threshold is the largest margin any impostor of its
    class reached, so on the held-out windows no impostor would pass; a class no impostor ever
    imitated gets 0 (the decision rule's floor applies)."""
    if windows.touches is None:
        raise ValueError("calibration needs windows that record which classes they overlap")
    top, margins = fused_margins(recognizer, windows)
    gesture = top < len(recognizer.classes)
    impostor = np.zeros(len(top), dtype=bool)
    impostor[gesture] = ~windows.touches[np.flatnonzero(gesture), top[gesture]]
    if not impostor.any():
        return None
    thresholds = {}
    for index, name in enumerate(recognizer.classes):
        own = margins[impostor & (top == index)]
        thresholds[name] = float(np.quantile(own, quantile)) if len(own) else 0.0
    return thresholds
