"""One meaning of "repeat": a gesture instance goes on while the windows show its class, and a
decision inside it repeats it, whatever single windows were rejected."""

import numpy as np
import pytest

from simgesture.recognition.decisions.instances import CONTINUES_S
from simgesture.recognition.decisions.online import OnlineRecognizer, SensorlessBackend
from simgesture.recognition.decisions.rules import DecisionSettings, WindowVerdict, softmax
from simgesture.vocabulary import GESTURES, Gesture

HOP = 0.25
SLOW = GESTURES.index(Gesture.SLOW_DOWN)
NULL = "null"


class Scripted(SensorlessBackend):
    """A recogniser whose window at each hop shows the scripted class: strongly, weakly (a
    window the agreement rule rejects, its top class still the gesture) or Null on top."""

    def __init__(self, script: dict[int, tuple]) -> None:
        self.script = script

    def verdict(self, t, streams=None):
        shown, strength = self.script.get(round(t / HOP), (NULL, 0.0))
        scores = np.zeros(len(GESTURES))
        null = 0.0
        if shown == NULL:
            null = 8.0
        else:
            scores[shown] = strength
        return WindowVerdict(t, scores, softmax(np.append(scores, null)), null=null)


def decisions(script: dict[int, tuple], rule: str, hops: int = 60):
    settings = DecisionSettings(rule=rule, null_margins=(1.0,) * len(GESTURES))
    recognizer = OnlineRecognizer(Scripted(script), settings)
    made = [recognizer.update(h * HOP, []) for h in range(1, hops + 1)]
    return [(d.time, d.gesture, d.repeat) for d in made if d.gesture is not None]


def held(cls, first: int, last: int, strength: float = 8.0) -> dict[int, tuple]:
    return {h: (cls, strength) for h in range(first, last + 1)}


@pytest.mark.parametrize("rule", ["agreement", "evidence"])
def test_a_slow_down_held_with_a_weak_window_inside_is_one_instance(rule):
    script = held(SLOW, 4, 28)
    script[14] = (SLOW, 0.5)  # a window the agreement rule rejects (low probability)
    script[20] = (NULL, 0.0)  # and one the recogniser scores Null
    made = decisions(script, rule)
    assert made and all(g is Gesture.SLOW_DOWN for _, g, _ in made)
    assert [r for _, _, r in made].count(False) == 1  # one Slow Down, applied once


@pytest.mark.parametrize("rule", ["agreement", "evidence"])
def test_two_slow_downs_count_as_two_only_with_the_rest_shown_between(rule):
    rest = round(CONTINUES_S / HOP) + 2  # hops of Null between the two performances
    apart = {**held(SLOW, 4, 12), **held(SLOW, 13 + rest, 22 + rest)}
    assert [r for _, _, r in decisions(apart, rule)].count(False) == 2
    close = {**held(SLOW, 4, 12), **held(SLOW, 14, 22)}  # 0.25 s of Null: one instance
    assert [r for _, _, r in decisions(close, rule)].count(False) == 1


def test_a_window_that_tops_no_class_shows_nothing():
    from simgesture.recognition.decisions.instances import shown_class

    assert shown_class(np.zeros(len(GESTURES)), None) is None  # the oracle on nothing
    assert shown_class(np.eye(len(GESTURES))[SLOW], None) == SLOW
    assert shown_class(np.eye(len(GESTURES))[SLOW], 2.0) is None  # Null on top
    assert shown_class(None, None) is None
