"""``simgesture live`` end to end, without a browser: a synthetic person's phone streams to
the command over its WebSocket in real time and flies the phone scenario to its end."""

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from simgesture.cli import main
from simgesture.live.phone_client import stream_person
from simgesture.live.synthetic_person import SyntheticPhonePerson
from simgesture.missions.scenario import load_scenario
from simgesture.paths import scenario_path
from simgesture.runlog.reader import read_log

SCENARIO = "phone/quadrotor_climb"


def start_live(tmp_path, *extra):
    command = [sys.executable, "-m", "simgesture.cli", "live", SCENARIO, "--port", "0"]
    process = subprocess.Popen(
        [*command, "--out", str(tmp_path / "run"), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines = []
    for line in process.stderr:
        lines.append(line)
        found = re.search(r"open on the phone: (\S+)", line)
        if found:
            return process, found.group(1), lines
    process.wait(timeout=30)
    raise AssertionError("simgesture live printed no address:\n" + "".join(lines))


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_a_synthetic_person_flies_the_phone_scenario_through_the_socket(tmp_path):
    # a Rerun gRPC server stands in for the viewer that watches the run live, saving what
    # it receives
    port, watched = free_port(), tmp_path / "watched.rrd"
    rerun = Path(sys.executable).with_name("rerun")
    viewer = subprocess.Popen(
        [str(rerun), "--serve-grpc", "--port", str(port), "--save", str(watched)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # `rerun` starts the real binary as a child: stop them both
    )
    try:
        time.sleep(1.0)
        process, url, _ = start_live(tmp_path, "--watch", f"rerun+http://127.0.0.1:{port}/proxy")
        scenario = load_scenario(scenario_path(f"{SCENARIO}.toml"))
        person = SyntheticPhonePerson(scenario, seed=3)
        sent = []
        driver = threading.Thread(target=lambda: sent.append(stream_person(url, person, 120.0)))
        driver.start()
        out, err = process.communicate(timeout=150)
        driver.join(timeout=10)
    finally:
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait(timeout=10)
    assert process.returncode == 0, err
    summary = json.loads(out)
    assert summary["success"] is True and summary["goals_completed"] == 1
    assert sent[0] > 0.9 * 60 * summary["wall_s"] * 0.8  # ~60 Hz from connect to the end
    report = json.loads((tmp_path / "run" / "live.json").read_text())
    assert report["headroom"] >= 3.0  # the loop keeps up with time to spare
    latencies = sorted(report["sample_to_decision_s"])
    assert latencies[len(latencies) // 2] < 0.3  # the newest sample waits for the next hop
    assert (tmp_path / "run" / "score.json").is_file()
    recorded = (tmp_path / "run" / "recording.rrd").stat().st_size
    assert watched.stat().st_size > 0.2 * recorded > 0  # the viewer got the run as it went


def test_a_session_collected_from_the_phone_reads_back_and_trains(tmp_path):
    from simgesture.streams.recorded import read_dataset

    command = [sys.executable, "-m", "simgesture.cli", "live", "--port", "0"]
    data = tmp_path / "mine"
    process = subprocess.Popen(
        [*command, "--collect", str(data), "--gestures", "Up,Down", "--repetitions", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    url = next(m.group(1) for line in process.stderr if (m := re.search(r"phone: (\S+)", line)))
    scenario = load_scenario(scenario_path(f"{SCENARIO}.toml"))
    person = SyntheticPhonePerson(scenario, seed=4)
    driver = threading.Thread(target=lambda: stream_person(url, person, 60.0))
    driver.start()
    _, err = process.communicate(timeout=90)
    driver.join(timeout=10)
    assert process.returncode == 0, err
    dataset = read_dataset(data)
    assert dataset.manifest.stream_ids == (
        "phone_right.acc",
        "phone_right.gyro",
        "phone_right.quat",
    )
    (session,) = dataset.sessions
    labels = [s.label for s in session.labels]
    assert labels.count("Up") == 1 and labels.count("Down") == 1 and labels[0] == "Null"
    acc = session.streams["phone_right.acc"]
    assert acc.rate_hz == 60.0 and len(acc.values) > 60 * 15
    rest = np.linalg.norm(acc.values[:120], axis=1)  # the protocol's first 2 s: held still
    assert abs(float(rest.mean()) - 1.0) < 0.05  # in g
    again = subprocess.run(
        [*command, "--collect", str(data), "--gestures", "Up"], capture_output=True, text=True
    )
    assert again.returncode != 0 and "P01/S1 exists" in again.stderr  # never overwritten
    # train takes it with no code: three sessions for leave-one-session-out folds (the two
    # more are copies of this one: the format is what is tested here, not the model)
    for name in ("S2", "S3"):
        shutil.copytree(data / "P01" / "S1", data / "P01" / name)
    trained = subprocess.run(
        [
            sys.executable,
            "-m",
            "simgesture.cli",
            "train",
            str(data),
            "--split",
            "loso",
            "--epochs",
            "1",
            "--out",
            str(tmp_path / "model"),
        ],
        capture_output=True,
        text=True,
    )
    assert trained.returncode == 0, trained.stderr
    assert list((tmp_path / "model").glob("folds/*/checkpoint.pt"))


def test_a_phone_that_leaves_is_a_lost_stream_and_ctrl_c_ends_the_run_scored(tmp_path):
    process, url, _ = start_live(tmp_path, "--time-limit", "120")
    scenario = load_scenario(scenario_path(f"{SCENARIO}.toml"))
    person = SyntheticPhonePerson(scenario, seed=3)
    stream_person(url, person, 8.0)  # it starts the engines and climbs, then the link drops
    time.sleep(4.0)  # the vehicle goes on without it: it must hold
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 3, err  # ended before the mission was done
    summary = json.loads(out)
    assert not summary["success"] and 10.0 < summary["wall_s"] < 60.0
    score = json.loads((tmp_path / "run" / "score.json").read_text())
    assert score["sensing_losses"] >= 1 and score["sensing_lost_s"] > 2.0
    assert score["collisions"] == 0 and score["intent_known"] is False
    assert "pending" in score["failure_reason"]
    # what the person meant is unknown: no figure judged by it is reported, not even 0
    for term in ("false_activations", "unintended_commands", "recall", "null_time_s"):
        assert score[term] is None and term in score["not_measured"]
    # the log keeps the phone's samples (a person cannot be synthesised again), and re-scores
    log = read_log(tmp_path / "run")
    assert log.complete and log.header["source"] == "live" and log.of("samples")
    flown = (tmp_path / "run" / "score.json").read_bytes()
    assert main(["rescore", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "score.json").read_bytes() == flown
    report = json.loads((tmp_path / "run" / "live.json").read_text())
    assert report["connections"] == 1 and report["disconnects"] == 1
    assert (tmp_path / "run" / "recording.rrd").stat().st_size > 0
