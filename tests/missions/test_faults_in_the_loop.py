"""Sensor faults in a mission: it goes on deciding from what is left, holds and lands when
too little is left, logs every change, and never commands from a stale window."""

from collections import defaultdict

import numpy as np
import pytest
from rerun.chunk import RrdReader

from simgesture.cli import main
from simgesture.missions.episode import Episode, run_scenario
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import ScenarioError, load_scenario
from simgesture.paths import scenario_path
from simgesture.study.plan import Condition, parse_fault_axis, with_faults

LEFT_WATCH = {"watch_left.acc", "watch_left.gyro", "watch_left.quat"}


def fly(faults: str, seed: int = 3, scenario: str = "quadrotor_waypoints"):
    episode = Episode(
        load_scenario(scenario_path(f"{scenario}.toml")),
        RunOptions(seed=seed, faults=faults, record=False),
    )
    score = episode.run()
    episode.env.close()
    return episode, score


@pytest.fixture(scope="module")
def left_watch_dropped():
    return fly("drop:watch_left@30", seed=1, scenario="quadrotor_corridor")


def test_a_mission_whose_left_watch_drops_at_30_s_keeps_deciding_from_the_rest(
    left_watch_dropped,
):
    episode, score = left_watch_dropped
    later = [d for d in episode.decisions if d.time > 31.0 and d.verdict is not None]
    assert later, "nothing decided after the watch dropped"
    assert all(not LEFT_WATCH & set(d.verdict.streams) for d in later)
    assert any(d.gesture is not None for d in later)  # commands go on
    assert score.stale_commands == 0 and score.sensing_losses == 0
    assert score.faults == "drop:watch_left@30"
    told = [(e.time, e.command, e.reason) for e in episode.events if e.kind == "sensor"]
    assert [c for _, c, _ in told] == ["stale"] * 3 + ["absent"] * 3
    assert told[0][0] == pytest.approx(30.5, abs=0.26)  # noticed after STALE_AFTER_S
    assert score.sensor_changes == 6


def test_a_mission_with_every_stream_dropped_holds_at_once_then_lands_and_stays_inside():
    episode, score = fly("drop:all@25")
    safety = [(e.time, e.command, e.reason) for e in episode.events if e.kind == "safety"]
    hold = next(s for s in safety if s[1] == "hold")
    assert "sensing lost" in hold[2] and hold[0] == pytest.approx(25.5, abs=0.26)
    land = next(s for s in safety if s[1] == "land")
    assert land[0] - hold[0] == pytest.approx(10.0, abs=0.02)  # land_after_s
    assert any(s[1] == "disarm" and s[0] > land[0] for s in safety)  # touched down
    assert not any(d.gesture is not None for d in episode.decisions if d.time > 25.0)
    assert not score.success and score.geofence_breaches == 0
    assert score.sensing_losses == 1 and score.sensing_lost_s > 0.9 * (score.sim_time_s - 26)
    assert "sensing lost 1 times" in score.failure_reason
    assert episode.vehicle.mode.name in ("DISARMED", "LANDED")


def test_sensing_back_resumes_the_mission():
    episode, score = fly("drop:all@25+5", seed=3)
    safety = [e.command for e in episode.events if e.kind == "safety"]
    assert "hold" in safety and "resume" in safety and "land" not in safety
    assert score.success, score.failure_reason
    assert 5.0 < score.sensing_lost_s < 5.0 + 0.5 + 3.0 + 0.5  # the drop, stale, refill


def test_a_scenario_can_list_faults_and_a_bad_one_names_the_file_and_the_table(tmp_path):
    text = scenario_path("quadrotor_waypoints.toml").read_text()
    good = tmp_path / "good.toml"
    good.write_text(
        text + '\n[[faults]]\nkind = "loss"\nfraction = 0.3\n\n'
        '[[faults]]\nkind = "drop"\ndevice = "glove_left"\nstart = 10\n'
    )
    assert str(load_scenario(good).faults) == "loss:0.3&drop:glove_left@10"
    bad = tmp_path / "bad.toml"
    bad.write_text(text + '\n[[faults]]\nkind = "drop"\ndevice = "wrist"\nstart = 10\n')
    with pytest.raises(ScenarioError, match=r"bad.toml: \[\[faults\]\] #1: device 'wrist'"):
        load_scenario(bad)


def test_a_fault_spec_with_an_unknown_device_is_exit_2_with_one_line(tmp_path, capsys):
    assert (
        main(
            ["run", "quadrotor_waypoints", "--faults", "drop:wrist@3", "--out", str(tmp_path / "r")]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "--faults: 'drop:wrist@3': device 'wrist' is not one a drop fault can touch" in err
    argv = [
        "study",
        "--scenarios",
        "quadrotor_waypoints",
        "--conditions",
        "model",
        "--faults",
        "none,loss:0.3,none",
        "--out",
        str(tmp_path / "s"),
    ]
    assert main(argv) == 2
    assert "--faults: none given twice" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_a_study_crosses_every_condition_with_every_fault_set_spelt_one_way():
    conditions = with_faults(
        (Condition.parse("model"), Condition.parse("oracle+evidence")),
        parse_fault_axis("none,drop:watch_left@30+30&loss:0.3"),
    )
    spelt = [str(c) for c in conditions]
    assert spelt == [
        "model",
        "model|drop:watch_left@30+30&loss:0.3",
        "oracle+evidence",
        "oracle+evidence|drop:watch_left@30+30&loss:0.3",
    ]
    assert [Condition.parse(s) for s in spelt] == list(conditions)
    with pytest.raises(ValueError, match="device 'nose'"):
        Condition.parse("model|drop:nose@3")


def test_the_recording_of_a_dropout_shows_the_stream_s_gap_and_its_changes(tmp_path):
    run_scenario(
        load_scenario(scenario_path("quadrotor_waypoints.toml")),
        RunOptions(
            recognizer="oracle", seed=0, out=tmp_path, camera_fps=0.0, faults="drop:watch_left@10+5"
        ),
    )
    times: dict[str, list[np.ndarray]] = defaultdict(list)
    lines: list[str] = []
    for chunk in RrdReader(tmp_path / "recording.rrd").stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if "sim_time" in batch.schema.names:
            ns = batch.column("sim_time").cast("int64").to_numpy()
            times[chunk.entity_path].append(ns / 1e9)
        if chunk.entity_path == "/teleop/events":
            lines += [str(t) for row in batch.column("TextLog:text").to_pylist() for t in row]
    dropped = np.concatenate(times["/sensors/watch_left/acc/x"])
    kept = np.concatenate(times["/sensors/watch_right/acc/x"])
    assert not np.any((dropped > 10.01) & (dropped < 15.0))  # the gap, as delivered
    assert np.any(dropped < 10.0) and np.any(dropped > 15.0)
    assert np.any((kept > 10.01) & (kept < 15.0))  # the other watch went on
    assert any("watch_left.acc stale" in line for line in lines)
    assert any("watch_left.acc live" in line for line in lines)
