"""In the loop: a held motion moves the vehicle without a gap while it is recognised and stops
within the timeout after; a one-shot command acts once per gesture, a rejected window inside
it notwithstanding, under both rules."""

import numpy as np
import pytest

from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.recognition.decisions.rules import WindowVerdict, softmax
from simgesture.runlog.schema import HOP, STATE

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
def test_a_held_straight_moves_without_a_gap_and_stops_once_released(tmp_path, rule):
    episode = fly(tmp_path, rule)
    records = episode.log.records
    straight = [
        r["t"] for r in records if r["kind"] == HOP and r["decision"]["gesture"] == "Straight"
    ]
    first, last = straight[0], straight[-1]
    assert last - first > 2.0  # held for seconds
    states = [(r["t"], r["state"]) for r in records if r["kind"] == STATE]
    during = [s for t, s in states if first < t <= last]
    assert not any(s.endswith("/ hold") for s in during), during  # no pulse
    stopped = next(t for t, s in states if t > last and s.endswith("/ hold"))
    timeout = episode.scenario.commander.momentary_timeout_s
    assert stopped - last <= timeout + 0.02  # stops within the timeout once released


@pytest.mark.parametrize("rule", ["agreement", "evidence"])
def test_a_slow_down_with_a_rejected_window_inside_halves_the_speed_once(tmp_path, rule):
    episode = fly(tmp_path, rule, blank=1.75)
    applied = [e for e in episode.events if e.kind == "accepted" and e.gesture == "Slow Down"]
    assert len(applied) == 1 and episode.commander.speed_scale == 0.5
