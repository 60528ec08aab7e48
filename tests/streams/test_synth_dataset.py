"""synth → write → read, end to end: the recorded format carries the synthetic operator."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from simgesture.cli import main
from simgesture.streams.devices import standard_manifest
from simgesture.streams.recorded import read_dataset, read_raw_session
from simgesture.streams.synth import plan_dataset, synthesize_session

SEED = 4


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("synth") / "data"
    assert (
        main(
            [
                "synth",
                "--out",
                str(root),
                "--participants",
                "1",
                "--sessions",
                "2",
                "--seed",
                str(SEED),
            ]
        )
        == 0
    )
    return root


def digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def test_writes_the_recorded_layout(dataset):
    names = set(digest(dataset))
    assert "dataset.toml" in names
    for session in ("P01/S1", "P01/S2"):
        for file in (
            "watch_left.csv",
            "watch_right.csv",
            "glove_left.csv",
            "glove_right.csv",
            "labels.csv",
        ):
            assert f"{session}/{file}" in names


def test_reading_back_gives_the_same_samples_and_labels(dataset):
    manifest = standard_manifest()
    style, conditions = plan_dataset(1, 2, SEED, manifest)[1]
    expected, _ = synthesize_session(style, conditions)
    read = read_raw_session(dataset, manifest, "P01", "S2")
    assert read.labels == expected.labels
    for device in manifest.devices:
        recording, got = expected.recordings[device.name], read.recordings[device.name]
        assert np.array_equal(got.time, recording.time)
        # The reader keeps the declared and sync columns (a glove's gyro is neither).
        kept = {c for cols in device.modalities.values() for c in cols} | set(device.sync_columns)
        assert list(got.columns) == [c for c in recording.columns if c in kept]
        for column, values in got.columns.items():
            assert np.array_equal(values, recording.columns[column]), (device.name, column)


def test_clap_alignment_recovers_each_device_clock_within_one_sample(dataset):
    manifest = standard_manifest()
    sessions = read_dataset(dataset).sessions
    true_ppm, fitted_ppm, tolerance_ppm = [], [], []
    for session, (_, conditions) in zip(sessions, plan_dataset(1, 2, SEED, manifest), strict=True):
        claps = [s for s in session.labels if s.label == "Clap"]
        span = claps[-1].end - claps[0].start  # s of reference time between the clap anchors
        for device in manifest.devices:
            truth = conditions.clocks[device.name]
            fitted = session.clock_maps[device.name]
            device_times = truth.origin + np.linspace(0.0, 500.0, 101)
            error = fitted.to_reference(device_times) - truth.to_reference(device_times)
            assert np.abs(error).max() < 1.0 / device.rate_hz, (session.key, device.name)
            # The drift itself is estimated: a device clock that runs drift_ppm fast maps back
            # with scale 1 / (1 + drift_ppm 1e-6). Tolerance: the drift error that accumulates
            # to half a sample over the span the claps cover.
            estimate = 1e6 * (1.0 / fitted.scale - 1.0)
            tolerance = 1e6 * 0.5 / device.rate_hz / span
            assert abs(estimate - truth.drift_ppm) < tolerance, (
                session.key,
                device.name,
                estimate,
                truth.drift_ppm,
            )
            true_ppm.append(truth.drift_ppm)
            fitted_ppm.append(estimate)
            tolerance_ppm.append(tolerance)
    true_ppm, fitted_ppm = np.array(true_ppm), np.array(fitted_ppm)
    # The clocks exercise drift of both signs beyond the tolerance, where a fit that ignored
    # the drift (scale 1) or got its sign wrong would miss; there the sign is right.
    clear = np.abs(true_ppm) > np.array(tolerance_ppm)
    assert (true_ppm[clear] > 0).any() and (true_ppm[clear] < 0).any()
    assert np.array_equal(np.sign(fitted_ppm[clear]), np.sign(true_ppm[clear]))


def test_synchronised_streams_line_up_with_the_labels(dataset):
    session = read_dataset(dataset).sessions[0]
    claps = [s for s in session.labels if s.label == "Clap"]
    assert len(claps) == 2
    for stream_id in ("watch_left.acc", "watch_right.acc"):
        acc = session.streams[stream_id]
        magnitude = np.linalg.norm(acc.values, axis=1)
        for clap in claps:
            # A sync segment runs from the first clap to the last: an impact at each end.
            for t in (clap.start, clap.end):
                near = np.abs(acc.times - t) <= 1.0 / acc.rate_hz
                around = (np.abs(acc.times - t) > 0.1) & (np.abs(acc.times - t) < 0.2)
                assert magnitude[near].max() > 2.5, (stream_id, t)
                assert magnitude[near].max() > 1.5 * magnitude[around].max(), (stream_id, t)


def test_same_seed_gives_byte_identical_files(dataset, tmp_path):
    again = tmp_path / "again"
    assert (
        main(
            [
                "synth",
                "--out",
                str(again),
                "--participants",
                "1",
                "--sessions",
                "2",
                "--seed",
                str(SEED),
            ]
        )
        == 0
    )
    # every byte the same, but the manifest's record of the command, which names its folder
    manifest = "dataset.toml"
    assert {k: v for k, v in digest(again).items() if k != manifest} == {
        k: v for k, v in digest(dataset).items() if k != manifest
    }
    recorded = [(dataset / manifest).read_text(), (again / manifest).read_text()]
    assert recorded[1] == recorded[0].replace(f"--out {dataset} ", f"--out {again} ")
    other = tmp_path / "other"
    assert (
        main(
            [
                "synth",
                "--out",
                str(other),
                "--participants",
                "1",
                "--sessions",
                "1",
                "--seed",
                str(SEED + 1),
            ]
        )
        == 0
    )
    assert digest(other)["P01/S1/watch_left.csv"] != digest(dataset)["P01/S1/watch_left.csv"]


def test_people_differ_more_than_sessions_of_one_person():
    """Participant-level style spreads wider than session-level nudges."""
    manifest = standard_manifest()
    plan = plan_dataset(3, 2, SEED, manifest)
    tempo = np.array([[c.motion.tempo for _, c in plan[i : i + 2]] for i in (0, 2, 4)])
    posture = np.array([[c.motion.posture for _, c in plan[i : i + 2]] for i in (0, 2, 4)])
    within = np.abs(tempo[:, 0] - tempo[:, 1]).mean()
    between = np.abs(tempo[:, None, 0] - tempo[None, :, 0])[np.triu_indices(3, 1)].mean()
    assert between > 2 * within
    within_posture = np.abs(posture[:, 0] - posture[:, 1]).mean()
    between_posture = np.abs(posture[0, 0] - posture[1, 0]).mean()
    assert between_posture > 2 * within_posture
