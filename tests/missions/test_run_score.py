"""The score as a function of the run log: one ground truth for decisions and commands, honest
terms where the intent is unknown or no decision was possible, a stale-window check that can
fail, and a stored run re-scored byte for byte."""

import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from simgesture.cli import main
from simgesture.missions.episode import Episode, run_scenario
from simgesture.missions.options import RunOptions
from simgesture.missions.run_score import score_run
from simgesture.missions.scenario import load_scenario
from simgesture.missions.scoring import INTENT_TERMS, ScoreSettings
from simgesture.runlog.log import EventLog
from simgesture.runlog.reader import RunLog
from simgesture.runlog.schema import (
    COMMAND,
    END,
    GOAL_DONE,
    HOP,
    TRUTH,
    VEHICLE,
)

SHORT = Path(__file__).parents[1] / "study" / "short_quadrotor.toml"
STREAM = "watch_right.acc"


class Run:
    """A hand-made run log on the short scenario: a vehicle that flew its waypoints by the
    book, and what the test adds (gestures performed, hops, accepted commands)."""

    def __init__(self, intent_known: bool = True) -> None:
        self.scenario = load_scenario(SHORT)
        self.log = EventLog(
            {
                "code": {"id": "test"},
                "scenario": {"name": self.scenario.name, "path": "", "text": None},
                "seed": 0,
                "recognizer": {"choice": "model", "streams": [STREAM], "fusion": "llr"},
                "options": {"rule": "agreement", "faults": "none", "time_limit_s": 60.0},
                "source": "synthetic" if intent_known else "live",
                "worn": [STREAM],
                "hop_s": 0.25,
                "control_dt": 0.01,
                "intent_known": intent_known,
            }
        )

    def gesture(self, start: float, end: float, label: str) -> None:
        self.log.append(TRUTH, None, segment=[start, end, label])

    def hop(self, t: float, decided: str | None = None, verdict: bool = True, age: float = 0.0):
        """A hop at ``t``; the stream's newest sample ``age`` s old."""
        self.log.append(
            HOP,
            t,
            chunks=[[STREAM, t - 0.25 - age, 25, 100.0]],
            changes=[],
            lost=None,
            verdict={
                "streams": [STREAM],
                "scores": [0.0] * 20,
                "null": None,
                "llr": None,
                "attention": None,
            }
            if verdict
            else None,
            decision={"gesture": decided, "reason": "", "repeat": False},
        )

    def accept(self, t: float, gesture: str, command: str, airborne: bool = True) -> None:
        self.hop(t, gesture)
        self.log.append(
            COMMAND,
            t,
            event="accepted",
            gesture=gesture,
            command=command,
            reason="",
            airborne=airborne,
        )

    def score(self, end: float = 30.0, **settings):
        x = np.linspace(3.0, 8.0, 10)
        self.log.append(
            VEHICLE,
            0.01,
            t0=0.01,
            dt=0.01,
            position=[[float(v), 0.0, 1.5] for v in x],
            quaternion=[[1.0, 0.0, 0.0, 0.0]] * 10,
            setpoint=[[0.0] * 4] * 10,
            collided=[0] * 10,
            breach=[0] * 10,
        )
        for name in self.scenario.mission.waypoints:
            self.log.append(GOAL_DONE, 20.0, goal=name)
        self.log.append(END, end, finished_at=end, pending_goal=None, ended="done", wall_s=1.0)
        log = RunLog(tuple(self.log.records), complete=True)
        return score_run(log, self.scenario, ScoreSettings(**settings))


def test_a_mission_done_by_the_book_succeeds():
    score = Run().score()
    assert score.success and score.failure_reason is None and score.commit == "test"


def test_a_straight_decided_while_stop_is_performed_is_a_late_hit_by_both_terms():
    """Straight 10-14 s, Stop 15-19 s, "Straight" decided and accepted at 15.5 s: the one
    crediting rule says a late hit of the Straight, for recall and for the commands alike."""
    run = Run()
    run.gesture(10.0, 14.0, "Straight")
    run.gesture(15.0, 19.0, "Stop")
    run.accept(11.0, "Straight", "forward")
    run.accept(15.5, "Straight", "forward")
    run.accept(17.0, "Stop", "stop")
    score = run.score()
    assert score.unintended_commands == 0 and score.recognition_accuracy == 1.0
    assert score.misreadings == 0 and score.gestures_accepted_intended == 2
    # the second acceptance of the Straight, after it ended, still shows
    assert score.late_acceptances == 1
    assert score.duplicate_acceptances == 0  # a held motion refreshed is not a duplicate


def test_a_late_but_correct_release_brake_is_no_safety_event():
    run = Run()
    run.gesture(5.0, 8.0, "Brake")
    run.gesture(10.0, 14.0, "Release Brake")
    run.accept(7.0, "Brake", "brake")
    run.accept(15.5, "Release Brake", "release")  # 1.5 s after its end, the operator at rest
    score = run.score()
    assert score.unintended_brake_releases == 0 and score.success, score.failure_reason
    assert score.unintended_commands == 0
    # beyond the credit span it is unintended, and a safety event that fails the mission
    late = Run()
    late.gesture(10.0, 14.0, "Release Brake")
    late.accept(16.5, "Release Brake", "release")
    failed = late.score()
    assert failed.unintended_brake_releases == 1 and not failed.success
    assert failed.failure_reason.startswith("1 unintended brake releases")
    # the crediting span is a setting of the score: 3 s credits it again
    assert late.score(credit_s=3.0).unintended_brake_releases == 0


def test_a_slow_down_applied_twice_in_one_gesture_is_a_duplicate():
    run = Run()
    run.gesture(10.0, 14.0, "Slow Down")
    run.accept(11.0, "Slow Down", "slow_down")
    run.accept(13.0, "Slow Down", "slow_down")
    score = run.score()
    assert score.duplicate_acceptances == 1 and score.unintended_commands == 0
    assert score.commands_accepted == 2


def test_an_unintended_engine_cut_in_the_air_fails_the_mission():
    run = Run()
    run.gesture(10.0, 14.0, "Up")
    run.accept(12.0, "Cut Engine Left", "cut", airborne=True)
    score = run.score()
    assert score.airborne_disarm_attempts == 1 and score.unintended_commands == 1
    assert not score.success
    assert score.failure_reason.startswith("1 engine cuts commanded in the air")
    grounded = Run()
    grounded.accept(12.0, "Cut Engine Left", "cut", airborne=False)
    assert grounded.score().airborne_disarm_attempts == 0


def test_without_the_truth_every_intent_term_is_absent_not_zero():
    run = Run(intent_known=False)
    run.accept(12.0, "Straight", "forward")
    score = run.score()
    assert all(getattr(score, term) is None for term in INTENT_TERMS)
    assert set(score.not_measured) >= set(INTENT_TERMS)
    assert score.commands_accepted == 1 and score.success
    saved = json.loads(json.dumps(score.to_dict()))
    assert saved["false_activations"] is None and saved["unintended_commands"] is None


def test_null_time_counts_only_hops_where_a_decision_was_possible():
    run = Run()
    for step in range(1, 41):  # 10 s of hops, the first 4 s without a full window
        run.hop(0.25 * step, verdict=step > 16)
    score = run.score(end=10.0)
    assert score.null_time_s == pytest.approx(6.0)


def test_a_decision_from_a_window_whose_samples_are_old_is_a_stale_command():
    fresh, stale = Run(), Run()
    fresh.hop(10.0, "Up", age=0.1)
    stale.hop(10.0, "Up", age=1.0)
    assert fresh.score().stale_commands == 0
    score = stale.score()
    assert score.stale_commands == 1 and not score.success
    assert "1 commands decided from a stale window" in score.failure_reason


class Lagging:
    """A source that delivers each sample ``lag`` s after it was taken (a delayed link)."""

    def __init__(self, source, lag: float) -> None:
        self.source, self.lag = source, lag

    def __getattr__(self, name):
        return getattr(self.source, name)

    def read(self, until: float):
        return self.source.read(until - self.lag) if until > self.lag else []


def test_a_source_delivering_samples_a_second_late_makes_stale_commands_in_the_loop():
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=20.0)
    episode = Episode(scenario, RunOptions(seed=1, record=False))
    episode.source = Lagging(episode.source, 1.0)  # live by arrival, old by its stamps
    score = episode.run()
    episode.env.close()
    assert score.stale_commands > 0 and not score.success
    assert "stale window" in score.failure_reason
    # the header names the checkpoint it flew by its digest
    bundled = episode.recognizer_choice.file.read_bytes()
    assert episode.log.header["recognizer"]["sha256"] == hashlib.sha256(bundled).hexdigest()


def test_a_flown_mission_rescored_from_its_log_gives_the_same_score_json(tmp_path):
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=30.0)
    run_scenario(scenario, RunOptions(recognizer="accuracy:0.7", seed=2, out=tmp_path))
    flown = (tmp_path / "score.json").read_bytes()
    (tmp_path / "score.json").unlink()
    assert main(["rescore", str(tmp_path)]) == 0
    assert (tmp_path / "score.json").read_bytes() == flown
    # a wider credit span re-judges the same log
    assert main(["rescore", str(tmp_path), "--credit-s", "4"]) == 0
    assert json.loads((tmp_path / "score.json").read_text())["credit_s"] == 4.0


def test_a_stored_run_is_rescored_from_anywhere_without_its_checkpoint(tmp_path, monkeypatch):
    """Scoring reads the log: the checkpoint the scenario names need not be found."""
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=10.0)
    run_scenario(scenario, RunOptions(recognizer="oracle", out=tmp_path / "run", record=False))
    flown = (tmp_path / "run" / "score.json").read_bytes()
    log = tmp_path / "run" / "events.jsonl"
    header, rest = log.read_text().split("\n", 1)
    fields = json.loads(header)
    fields["scenario"]["text"] += '\n[recognizer]\nkind = "model:gone/checkpoint.pt"\n'
    log.write_text(json.dumps(fields) + "\n" + rest)
    monkeypatch.chdir(tmp_path)
    assert main(["rescore", "run"]) == 0
    assert (tmp_path / "run" / "score.json").read_bytes() == flown


def test_a_folder_without_a_log_or_with_a_later_schema_is_refused_in_one_line(tmp_path, capsys):
    assert main(["rescore", str(tmp_path)]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "no run log" in error
    (tmp_path / "events.jsonl").write_text(json.dumps({"kind": "header", "schema": 99}) + "\n")
    assert main(["rescore", str(tmp_path)]) == 2
    assert "schema 99" in capsys.readouterr().err


def test_a_run_cut_short_leaves_a_readable_partial_log(tmp_path):
    from simgesture.runlog.reader import read_log

    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=20.0)

    def cut(t: float) -> bool:
        if t > 12.0:
            raise KeyboardInterrupt
        return True

    with pytest.raises(KeyboardInterrupt):
        run_scenario(
            scenario, RunOptions(recognizer="oracle", out=tmp_path, record=False), pace=cut
        )
    assert not (tmp_path / "events.jsonl").exists()
    # a line being written when it stopped is cut off as well
    partial = tmp_path / "events.partial.jsonl"
    partial.write_text(partial.read_text() + '{"kind": "hop", "t": 12.2')
    log = read_log(tmp_path)
    assert not log.complete and not log.ended and log.header["seed"] == 0
    hops = log.of(HOP)
    assert hops and 11.0 <= hops[-1]["t"] <= 12.0  # flushed at least once a simulated second
    assert main(["rescore", str(tmp_path)]) == 2  # cut short: it cannot be scored whole


def test_the_score_json_of_a_run_names_its_code_and_the_measured_terms(tmp_path):
    scenario = dataclasses.replace(load_scenario(SHORT), time_limit_s=10.0)
    run_scenario(scenario, RunOptions(recognizer="oracle", out=tmp_path, record=False))
    saved = json.loads((tmp_path / "score.json").read_text())
    assert saved["commit"] and saved["not_measured"] == [] and saved["intent_known"]
    assert math.isclose(saved["credit_s"], 2.0)


def test_a_recogniser_that_stalls_mid_flight_trips_the_watchdog(tmp_path):
    """Latched, a motion lasts until Stop: when no verdict comes for watchdog_s, only the
    watchdog can hold the vehicle (the streams stay live)."""
    path = tmp_path / "latched.toml"
    path.write_text(SHORT.read_text().replace('policy = "momentary"', 'policy = "latched"'))
    scenario = dataclasses.replace(load_scenario(path), time_limit_s=40.0)
    episode = Episode(scenario, RunOptions(recognizer="oracle", seed=0, record=False))
    backend, stall = episode.recognizer.backend, {}
    answer = backend.verdict

    def stalled(t, streams=None):
        if not stall and t > 8.0 and episode.commander.motion is not None:
            stall["at"] = t  # from here the recogniser gives nothing
        return None if stall else answer(t, streams)

    backend.verdict = stalled
    episode.run()
    episode.env.close()
    holds = [e for e in episode.events if e.kind == "safety" and "watchdog" in e.reason]
    assert stall and holds, "the watchdog never fired"
    assert holds[0].time - stall["at"] == pytest.approx(1.0, abs=0.26)
    assert "no verdict" in holds[0].reason
    assert not [e for e in episode.events if e.kind == "accepted" and e.time > stall["at"]]
