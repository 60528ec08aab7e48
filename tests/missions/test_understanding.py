"""The scorer's diagnostic says when the loop did not understand its operator, and what it
suspects."""

import numpy as np

from simgesture.missions.understanding import (
    NOT_UNDERSTOOD_AFTER,
    HopVerdict,
    UnderstandingMonitor,
)
from simgesture.recognition.decisions.crediting import CREDIT_S
from simgesture.streams.types import Segment
from simgesture.vocabulary import GESTURES, Gesture

STREAMS = ("watch_left.acc", "watch_right.acc")


def verdict(favoured: Gesture) -> tuple[np.ndarray, np.ndarray]:
    """A window's class probabilities favouring ``favoured``, and its per-stream LLRs."""
    probabilities = np.full(len(GESTURES) + 1, 0.01)
    probabilities[GESTURES.index(favoured)] = 0.8
    return probabilities, np.zeros((len(STREAMS), len(GESTURES)))


def fly(performed: list[Gesture], decide, favour, llr_of_own=(0.0, 0.0)):
    """Each gesture 2 s long, 1 s apart, decided (``decide``) once, 1 s into it; hops of
    0.25 s until every credit span has ended. ``favour``: the class the verdicts favour."""
    labels = tuple(Segment(3.0 * i, 3.0 * i + 2.0, g.label) for i, g in enumerate(performed))
    monitor = UnderstandingMonitor(STREAMS)
    for t in np.arange(0.0, 3.0 * len(performed) + CREDIT_S + 1.0, 0.25):
        index = int(t // 3.0)
        gesture = performed[index] if index < len(performed) and t % 3.0 <= 2.0 else None
        probabilities, llr = verdict(favour(gesture) if gesture else Gesture.from_label("Up"))
        if gesture is not None:
            llr[:, GESTURES.index(gesture)] = llr_of_own
        decided = decide(gesture) if gesture is not None and t % 3.0 == 1.0 else None
        monitor.update(t, HopVerdict(decided, probabilities, llr), labels[: index + 1])
    return monitor.suspicions


LEFTS = [Gesture.from_label("Left"), Gesture.from_label("Engine Start Left")] * 2


def test_understood_gestures_raise_nothing():
    assert fly(LEFTS, decide=lambda g: g, favour=lambda g: g) == []


def test_mirrored_readings_are_suspected_as_a_side_convention():
    alerts = fly(LEFTS, decide=lambda g: g.mirror, favour=lambda g: g.mirror)
    assert len(alerts) == 1 and alerts[0].suspect == "side convention"
    assert len(alerts[0].gestures) == NOT_UNDERSTOOD_AFTER


def test_one_stream_against_the_others_is_suspected_as_a_sensor():
    up = [Gesture.from_label("Up"), Gesture.from_label("Down"), Gesture.from_label("Brake")]
    alerts = fly(up, decide=lambda g: None, favour=lambda g: g, llr_of_own=(-3.0, 2.0))
    assert [a.suspect for a in alerts] == ["sensor"]
    assert "watch_left.acc" in alerts[0].detail


def test_missed_gestures_with_no_pattern_are_outside_the_range():
    up = [Gesture.from_label("Up"), Gesture.from_label("Down"), Gesture.from_label("Brake")]
    alerts = fly(up, decide=lambda g: None, favour=lambda g: Gesture.from_label("Follow"))
    assert [a.suspect for a in alerts] == ["outside the recogniser's range"]


def test_fewer_than_the_threshold_in_a_row_raise_nothing():
    performed = [Gesture.from_label("Up"), Gesture.from_label("Down"), Gesture.from_label("Brake")]
    decide = {performed[0]: None, performed[1]: performed[1], performed[2]: None}
    assert fly(performed, decide=decide.get, favour=lambda g: g) == []
