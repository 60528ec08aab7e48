"""The loop's "not understood" alert, from what it observes alone: a person who keeps
gesturing with nothing understood, or a mission stalled with a goal pending, raises it; a
mission flown as asked does not."""

import dataclasses
from pathlib import Path

import numpy as np

from simgesture.missions.alert import GESTURING_WINDOW_S, STALLED_S, NotUnderstoodAlert
from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.recognition.decisions.rules import WindowVerdict, softmax
from simgesture.runlog.schema import ALERT

SHORT = Path(__file__).parents[1] / "study" / "short_quadrotor.toml"


def test_it_fires_once_a_stall_or_unanswered_gesturing_lasts_and_rearms_on_a_command():
    alert = NotUnderstoodAlert()
    hops = np.arange(1, 200) * 0.25
    fired = [a for t in hops if (a := alert.update(t, True, False, True))]
    assert [a.time for a in fired] == [GESTURING_WINDOW_S]  # once, however long it lasts
    assert "gesturing, not understood" in fired[0].reason
    assert alert.update(60.0, False, True, True) is None  # a command accepted: re-armed
    quiet = NotUnderstoodAlert()
    stalled = [a for t in hops if (a := quiet.update(t, False, False, True))]
    assert [a.time for a in stalled] == [STALLED_S] and "stalled" in stalled[0].reason
    done = NotUnderstoodAlert()  # every goal done: resting is no stall
    assert not [a for t in hops if done.update(t, False, False, False)]


def fly(weak: bool, time_limit: float = 50.0):
    """The short mission by the oracle; ``weak``: its windows show each gesture too weakly
    for the decision rule (the person gestures, the loop never decides)."""
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=time_limit)
    episode = Episode(scenario, RunOptions(recognizer="oracle", seed=0, record=False))
    answer = episode.recognizer.backend.verdict

    def verdict(t, streams=None):
        scores = answer(t, streams).scores / 16.0  # 0.5 for the gesture: low probability
        return WindowVerdict(t, scores, softmax(scores))

    if weak:
        episode.recognizer.backend.verdict = verdict
    score = episode.run()
    episode.env.close()
    return episode, score


def test_a_person_never_understood_raises_it_in_the_loop_without_the_truth():
    episode, score = fly(weak=True)
    (alert, *_) = [r for r in episode.log.records if r["kind"] == ALERT]
    assert alert["t"] <= GESTURING_WINDOW_S + 5.0 and "not understood" in alert["reason"]
    assert score.alerts >= 1 and score.first_alert_s == alert["t"]
    assert score.failed_at_s == score.sim_time_s and score.first_alert_s <= score.sim_time_s - 10
    assert any(e.kind == "alert" for e in episode.events)  # in the command log, so recorded
    assert episode.last_alert is not None and episode.last_alert.time == alert["t"]
    from simgesture.live.run import _Status  # what the live page shows a person

    status = _Status()
    status.refresh(episode, score.sim_time_s)
    assert "not understood" in status.snapshot["alert"]


def test_a_mission_flown_as_asked_raises_none():
    _, score = fly(weak=False, time_limit=120.0)
    assert score.success and score.alerts == 0 and score.first_alert_s is None
