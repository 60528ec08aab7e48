"""How well a checkpoint decides from each subset of its devices, and which subsets suffice.

A device's streams are lost together (a watch's acc, gyro and quat share its link), so what
a mission can be left with is a subset of devices. For every non-empty subset, the accuracy on
gesture windows with only that subset present is measured on held-out people (``train`` does
it on the validation participants; ``simgesture sensors`` on any people) and kept in the
checkpoint's ``info["device_subsets"]`` with what it was measured on.
A subset is *usable* when that accuracy reaches ``MIN_SUBSET_ACCURACY``: below it, decisions
would be mostly wrong, and the vehicle is better held (``teleop.commander``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from simgesture.recognition.data.windows import GESTURE, Windows
from simgesture.streams.types import device_of

INFO_KEY = "device_subsets"
MIN_SUBSET_ACCURACY = 0.5  # gesture-window accuracy a subset needs to be decided from


def subset_name(devices: Iterable[str]) -> str:
    """One spelling per subset: its device names sorted, joined by ``+``."""
    return "+".join(sorted(set(devices)))


def devices_of(stream_ids: Iterable[str]) -> tuple[str, ...]:
    """The devices of ``stream_ids``, in first-seen order."""
    return tuple(dict.fromkeys(device_of(s) for s in stream_ids))


def measure_subsets(
    recognizer,
    windows: Windows,
    classes: list[str],
    progress: Callable[[str, float], None] | None = None,
) -> dict[str, float]:
    """Subset name -> accuracy on the gesture windows of ``windows`` (labels in ``classes``,
    a dataset's manifest order) with only that subset's streams given to ``recognizer``;
    ``progress(subset, accuracy)`` after each."""
    gesture = windows.kinds == GESTURE
    index = {name: i for i, name in enumerate(recognizer.classes)}
    labels = np.array([index.get(classes[label], -1) for label in windows.labels[gesture]])
    inputs = {s: v[gesture] for s, v in windows.inputs.items()}
    devices = devices_of(recognizer.stream_ids)
    figures = {}
    for size in range(1, len(devices) + 1):
        for subset in itertools.combinations(devices, size):
            given = {s: v for s, v in inputs.items() if device_of(s) in subset}
            output = recognizer.classify(given)
            predicted = output.with_null().argmax(dim=1).numpy()
            figures[subset_name(subset)] = float(np.mean(predicted == labels))
            if progress is not None:
                progress(subset_name(subset), figures[subset_name(subset)])
    return figures


def subset_info(
    recognizer,
    windows: Windows,
    classes: list[str],
    measured_on: str,
    progress: Callable[[str, float], None] | None = None,
) -> dict[str, Any]:
    """What a checkpoint keeps under ``INFO_KEY``: the accuracies and what they were
    measured on."""
    accuracy = measure_subsets(recognizer, windows, classes, progress)
    return {"measured_on": measured_on, "accuracy": accuracy}


def is_usable(info: dict, devices: Iterable[str]) -> tuple[bool, str]:
    """Whether a checkpoint (its ``info``) can decide from ``devices`` alone, and why not."""
    devices = tuple(devices)
    if not devices:
        return False, "no sensor stream is live"
    figures = (info.get(INFO_KEY) or {}).get("accuracy")
    if figures is None:  # a checkpoint from before this was measured: any device will do
        return True, ""
    accuracy = figures.get(subset_name(devices))
    if accuracy is None:
        return False, f"{subset_name(devices)} was never measured for this checkpoint"
    if accuracy < MIN_SUBSET_ACCURACY:
        return False, (
            f"{subset_name(devices)} alone decides {accuracy:.0%} of gestures right "
            f"(below {MIN_SUBSET_ACCURACY:.0%})"
        )
    return True, ""
