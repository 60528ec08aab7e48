"""Timing limits of the recorded format: ``rate_tolerance`` and ``max_gap_s`` in the manifest (top
level and per device), the reader's overrides, and leaving bad sessions out.

The dataset: one watch declared at 40 Hz, four sessions of 12 s — P01 at 40 Hz, P02 really at
30 Hz (25 % slow), P03 at 52 Hz (30 % fast) and P04 at 40 Hz with a 0.35 s gap (and P05 at
25 Hz, where a test asks for it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from simgesture.streams.recorded import (
    RecordedFormatError,
    read_dataset,
    read_manifest,
    read_session,
)
from simgesture.streams.types import DeviceRecording, DeviceSpec, Manifest, RawSession, Segment
from simgesture.streams.writer import write_raw_session

DECLARED_HZ = 40.0
SECONDS = 12.0
AXES = ("ax", "ay", "az")
DEVICE = DeviceSpec("watch", "left", DECLARED_HZ, {"acc": AXES})
LABELS = (Segment(1.0, 4.0, "Wave"), Segment(6.0, 9.0, "Null"))
GAP_AFTER = 200  # P04 loses the samples after this many, for 0.35 s
GAP_ROWS = 13  # 14 intervals of 1/40 s become one
SESSIONS = {
    "P01": (40.0, False),
    "P02": (30.0, False),
    "P03": (52.0, False),
    "P04": (40.0, True),
    "P05": (25.0, False),
}
REFUSED = {
    "P02": "P02/S1/watch.csv: measured sample rate 30.00 Hz is more than 20% off the declared "
    "rate_hz 40 Hz (rate_tolerance 0.2)",
    "P03": "P03/S1/watch.csv: measured sample rate 52.00 Hz is more than 20% off the declared "
    "rate_hz 40 Hz (rate_tolerance 0.2)",
    # the first sample after the gap is data row GAP_AFTER + 1, file line GAP_AFTER + 2
    "P04": f"P04/S1/watch.csv:{GAP_AFTER + 2}: gap of 0.350 s before this sample is longer than "
    "the 0.25 s limit (max_gap_s)",
}
TOLERANT = "rate_tolerance = 0.5\nmax_gap_s = 1.0\n"
STRICT = "rate_tolerance = 0.1\nmax_gap_s = 0.1\n"


def signal(t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.sin(2 * np.pi * f * t) for f in (0.3, 0.5, 0.7)])


def recording(rate: float, gapped: bool) -> DeviceRecording:
    t = np.round(np.arange(int(SECONDS * rate) + 1) / rate, 6)
    if gapped:
        t = np.delete(t, np.s_[GAP_AFTER : GAP_AFTER + GAP_ROWS])
    values = np.round(signal(t), 6)
    return DeviceRecording("watch", t, dict(zip(AXES, values.T, strict=True)))


def write_timing_dataset(
    root: Path,
    top: str = "",
    device: str = "",
    participants: tuple[str, ...] = ("P01", "P02", "P03", "P04"),
) -> Path:
    """The dataset above (or some of its participants) under ``root``; ``top`` and ``device`` are
    TOML lines for the manifest's top level and its ``[[devices]]`` table."""
    manifest = Manifest("timing", ("Wave",), (DEVICE,), null_label="Null")
    for participant in participants:
        rate, gapped = SESSIONS[participant]
        raw = RawSession(participant, "S1", {"watch": recording(rate, gapped)}, LABELS)
        write_raw_session(root, manifest, raw)
    (root / "dataset.toml").write_text(
        f'format = "simgesture-recorded/1"\nname = "timing"\nclasses = ["Wave"]\n'
        f'null_label = "Null"\n{top}\n[[devices]]\nname = "watch"\nside = "left"\n'
        f'rate_hz = 40.0\n{device}\n[devices.modalities]\nacc = ["ax", "ay", "az"]\n'
    )
    return root


def keys(dataset) -> list[str]:
    return [s.key for s in dataset.sessions]


@pytest.mark.parametrize("participant", sorted(REFUSED))
def test_defaults_refuse_each_bad_session_naming_file_and_problem(
    tmp_path: Path, participant: str
) -> None:
    root = write_timing_dataset(tmp_path / "ds", participants=(participant,))
    with pytest.raises(RecordedFormatError) as error:
        read_session(root, read_manifest(root), participant, "S1")
    assert str(error.value) == REFUSED[participant]


def test_defaults_refuse_the_dataset_at_its_first_bad_session(tmp_path: Path) -> None:
    with pytest.raises(RecordedFormatError) as error:
        read_dataset(write_timing_dataset(tmp_path / "ds"))
    assert str(error.value) == REFUSED["P02"]


def test_manifest_limits_accept_and_resample_every_session(tmp_path: Path) -> None:
    dataset = read_dataset(write_timing_dataset(tmp_path / "ds", top=TOLERANT))
    assert keys(dataset) == ["P01/S1", "P02/S1", "P03/S1", "P04/S1"]
    assert dataset.manifest.rate_tolerance == 0.5 and dataset.manifest.max_gap_s == 1.0
    for session in dataset.sessions:
        acc = session.streams["watch.acc"]
        assert acc.rate_hz == DECLARED_HZ and acc.start == 0.0
        assert len(acc.values) == int(SECONDS * DECLARED_HZ) + 1
        # linear interpolation of a 0.7 Hz sine sampled at 30 Hz or more: within 3e-3 (away
        # from P04's gap, where the straight line across 0.35 s is further off)
        gap = (GAP_AFTER - 1) / DECLARED_HZ, (GAP_AFTER + GAP_ROWS) / DECLARED_HZ
        away = (acc.times <= gap[0]) | (acc.times >= gap[1])
        np.testing.assert_allclose(acc.values[away], signal(acc.times[away]), rtol=0, atol=3e-3)
    repairs = {s.key: s.repairs for s in dataset.sessions}
    assert repairs == {
        "P01/S1": (),
        "P02/S1": (),
        "P03/S1": (),
        "P04/S1": ("P04/S1/watch.csv: filled 1 gap (longest 0.350 s) by interpolation",),
    }


def test_a_device_slower_than_declared_has_no_gaps_at_its_own_rate(tmp_path: Path) -> None:
    # 25 Hz steps are 1.6 declared intervals, yet not gaps: a gap is measured against the
    # device's own typical step where that is the longer
    root = write_timing_dataset(tmp_path / "ds", participants=("P05",))
    (session,) = read_dataset(root, rate_tolerance=0.5).sessions
    assert session.repairs == () and len(session.streams["watch.acc"].values) == 481


def test_the_device_value_wins_over_the_top_level(tmp_path: Path) -> None:
    lenient_device = write_timing_dataset(tmp_path / "a", top=STRICT, device=TOLERANT)
    assert len(read_dataset(lenient_device).sessions) == 4
    strict_device = write_timing_dataset(tmp_path / "b", top=TOLERANT, device=STRICT)
    with pytest.raises(RecordedFormatError) as error:
        read_dataset(strict_device)
    assert str(error.value) == REFUSED["P02"].replace("20%", "10%").replace("0.2)", "0.1)")
    with pytest.raises(RecordedFormatError) as error:
        read_dataset(strict_device, rate_tolerance=0.5)
    assert str(error.value) == REFUSED["P04"].replace("0.25 s", "0.1 s")


def test_overrides_win_over_the_manifest(tmp_path: Path) -> None:
    assert (
        len(read_dataset(write_timing_dataset(tmp_path / "a"), 1.0, rate_tolerance=0.5).sessions)
        == 4
    )
    tolerant = write_timing_dataset(tmp_path / "b", top=TOLERANT, device=TOLERANT)
    with pytest.raises(RecordedFormatError, match=r"^P04/S1/watch\.csv:202: gap of 0\.350 s"):
        read_dataset(tolerant, max_gap_s=0.3)
    with pytest.raises(RecordedFormatError, match=r"^P02/S1/watch\.csv: measured sample rate"):
        read_dataset(tolerant, rate_tolerance=0.2)


def test_skipping_leaves_out_only_the_bad_session_with_its_reason(tmp_path: Path) -> None:
    root = write_timing_dataset(tmp_path / "ds", top="rate_tolerance = 0.5\n")
    seen = []
    dataset = read_dataset(
        root, progress=lambda done, total, key: seen.append((done, key)), skip_bad_sessions=True
    )
    assert keys(dataset) == ["P01/S1", "P02/S1", "P03/S1"]
    assert dataset.skipped == (REFUSED["P04"],)
    assert seen == [(1, "P01/S1"), (2, "P02/S1"), (3, "P03/S1"), (4, "P04/S1")]
    everything = read_dataset(root, 1.0, skip_bad_sessions=True)
    assert len(everything.sessions) == 4 and everything.skipped == ()


def test_skipping_every_session_is_an_error(tmp_path: Path) -> None:
    root = write_timing_dataset(tmp_path / "ds", participants=("P02", "P03"))
    with pytest.raises(RecordedFormatError) as error:
        read_dataset(root, skip_bad_sessions=True)
    assert str(error.value) == (
        f"{root}: every session (2) was rejected and skipped; the first: {REFUSED['P02']}"
    )


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"max_gap_s": 0.0}, "max_gap_s must be a positive number of seconds, got 0.0"),
        ({"rate_tolerance": 1.0}, "rate_tolerance must be a fraction between 0 and 1"),
        ({"rate_tolerance": float("nan")}, "rate_tolerance must be a number, got nan"),
    ],
)
def test_bad_overrides_are_rejected(tmp_path: Path, overrides: dict, message: str) -> None:
    root = write_timing_dataset(tmp_path / "ds", participants=("P01",))
    with pytest.raises(ValueError, match=f"^{message}"):
        read_dataset(root, **overrides)
