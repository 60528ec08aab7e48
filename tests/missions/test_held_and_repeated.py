"""In the loop: a one-shot command acts once per gesture, a rejected window inside it
notwithstanding, under both rules."""

import numpy as np
import pytest

from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.recognition.decisions.rules import WindowVerdict, softmax

SCRIPTED = """
name = "held-and-repeated"
vehicle = "rover"
time_limit_s = 30
[operator]
kind = "scripted"
position = [-3.0, 0.0]
script = [
  { at = 0.5, gesture = "Engine Start Right" },
  { at = 6.0, gesture = "Straight" },
  { at = 14.0, gesture = "Slow Down" },
  { at = 22.0, gesture = "Cut Engine Right" },
]
[world]
arena_half_size = 10.0
"""


def fly(tmp_path, rule: str, blank: float | None = None):
    """The script flown by the oracle under ``rule``; ``blank``: the hop at that many seconds
    after Slow Down's first acceptance gets a window the recogniser scores Null."""
    path = tmp_path / "scripted.toml"
    path.write_text(SCRIPTED)
    episode = Episode(load_scenario(path), RunOptions(recognizer="oracle", rule=rule, seed=0))
    backend, seen = episode.recognizer.backend, {}
    answer = backend.verdict

    def verdict(t, streams=None):
        first = seen.get("slow")
        if blank is not None and first is not None and abs(t - first - blank) < 1e-6:
            scores, null = np.zeros(len(answer(t).scores)), 8.0
            return WindowVerdict(t, scores, softmax(np.append(scores, null)), null=null)
        return answer(t, streams)

    backend.verdict = verdict
    original = episode.commander.on_gesture

    def on_gesture(t, gesture, vehicle, repeat=False):
        if gesture.label == "Slow Down":
            seen.setdefault("slow", t)
        return original(t, gesture, vehicle, repeat)

    episode.commander.on_gesture = on_gesture
    episode.run()
    episode.env.close()
    return episode


@pytest.mark.parametrize("rule", ["agreement", "evidence"])
def test_a_slow_down_with_a_rejected_window_inside_halves_the_speed_once(tmp_path, rule):
    episode = fly(tmp_path, rule, blank=1.75)
    applied = [e for e in episode.events if e.kind == "accepted" and e.gesture == "Slow Down"]
    assert len(applied) == 1 and episode.commander.speed_scale == 0.5
