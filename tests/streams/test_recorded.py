"""Recorded format: writer/reader round trip, clap synchronisation, resampling, labels.

The builders at the top make small hand-made sessions (a 100 Hz watch and a 50 Hz glove, 30 s,
five claps at the start and at the end); ``test_recorded_corruption`` reuses them.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

from simgesture.streams.recorded import (
    RecordedFormatError,
    discover_sessions,
    find_clap_bursts,
    read_dataset,
    read_manifest,
    read_raw_session,
    read_session,
    synchronise,
)
from simgesture.streams.types import (
    ClockMap,
    DeviceRecording,
    DeviceSpec,
    Manifest,
    RawSession,
    Segment,
)
from simgesture.streams.writer import (
    format_toml,
    manifest_to_dict,
    write_dataset,
    write_manifest,
)

# --------------------------------------------------------------------------------------------
# Builders

CLASSES = ("Brake", "Move Ahead", "Turn Left")
DURATION = 30.0
CLAP_WIDTH_S = 0.010
CLAP_HEIGHT_G = 3.0
START_CLAPS = 1.0 + 0.4 * np.arange(5)
END_CLAPS = 26.0 + 0.4 * np.arange(5)
LABELS = (
    Segment(1.0, 2.6, "Clap"),
    Segment(3.0, 6.0, "Null"),
    Segment(6.0, 9.0, "Brake"),
    Segment(10.0, 14.0, "Move Ahead"),
    Segment(15.0, 19.5, "Turn Left"),
    Segment(19.5, 25.0, "Null"),
    Segment(26.0, 27.6, "Clap"),
)
ACC = ("accelerationX", "accelerationY", "accelerationZ")
GYRO = ("rotationRateX", "rotationRateY", "rotationRateZ")
QUAT = ("quaternionW", "quaternionX", "quaternionY", "quaternionZ")
CAPA = ("cap_0", "cap_1", "cap_2", "cap_3")
GLOVE_ACC = ("accX", "accY", "accZ")  # the glove's own IMU: not a modality, only for claps
DECIMALS = {
    **dict.fromkeys(ACC + GYRO + GLOVE_ACC, 5),
    **dict.fromkeys(QUAT, 6),
    **dict.fromkeys(CAPA, 0),
    "temperature": 2,
}


def make_manifest(method: str = "none", exclude: tuple[str, ...] = ()) -> Manifest:
    watch = DeviceSpec(
        name="watch_left",
        side="left",
        rate_hz=100.0,
        modalities={"acc": ACC, "gyro": GYRO, "quat": QUAT},
        sync_columns=ACC,
    )
    glove = DeviceSpec(
        name="glove_left",
        side="left",
        rate_hz=50.0,
        modalities={"capa": CAPA},
        time_column="t",
        sync_columns=GLOVE_ACC,
    )
    return Manifest(
        name="test-recorded",
        classes=CLASSES,
        devices=(watch, glove),
        null_label="Null",
        sync_label="Clap",
        exclude=exclude,
        sync_method=method,
    )


@dataclass(frozen=True)
class Clock:
    """A device clock: device time = (1 + drift) * reference time + offset."""

    drift: float = 0.0
    offset: float = 0.0


def sample_times(rate: float, clock: Clock) -> tuple[np.ndarray, np.ndarray]:
    """(device times as stored, the reference times they truly correspond to)."""
    device = np.round(clock.offset + np.arange(int(DURATION * rate) + 1) / rate, 6)
    return device, (device - clock.offset) / (1.0 + clock.drift)


def clap_signal(t_ref: np.ndarray, claps: tuple[bool, bool] = (True, True)) -> np.ndarray:
    times = np.concatenate([START_CLAPS] * claps[0] + [END_CLAPS] * claps[1] + [np.empty(0)])
    spikes = np.exp(-0.5 * ((t_ref[:, None] - times[None, :]) / CLAP_WIDTH_S) ** 2)
    return CLAP_HEIGHT_G * spikes.sum(axis=1)


def rounded(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {name: np.round(values, DECIMALS[name]) for name, values in columns.items()}


def watch_recording(
    clock: Clock = Clock(), claps: tuple[bool, bool] = (True, True), seed: int = 1
) -> DeviceRecording:
    rng = np.random.default_rng(seed)
    t_dev, t = sample_times(100.0, clock)
    n = len(t)
    acc = np.column_stack(
        [
            0.05 * np.sin(2 * np.pi * 0.3 * t),
            0.1 * np.sin(2 * np.pi * 0.5 * t + 1.0),
            1.0 + 0.05 * np.cos(2 * np.pi * 0.2 * t) + clap_signal(t, claps),
        ]
    ) + rng.normal(0.0, 0.002, (n, 3))
    gyro = np.column_stack([np.sin(2 * np.pi * f * t) for f in (0.4, 0.7, 0.9)])
    angle = 1.5 * np.sin(2 * np.pi * 0.1 * t)
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    quat = np.column_stack([np.cos(angle / 2), np.sin(angle / 2)[:, None] * axis])
    quat[(t > 20.0) & (t < 22.0)] *= -1.0  # same rotations, other hemisphere
    columns = {
        **dict(zip(ACC, acc.T, strict=True)),
        **dict(zip(GYRO, gyro.T, strict=True)),
        **dict(zip(QUAT, quat.T, strict=True)),
    }
    return DeviceRecording("watch_left", t_dev, rounded(columns))


def glove_recording(
    clock: Clock = Clock(), claps: tuple[bool, bool] = (True, True), seed: int = 2
) -> DeviceRecording:
    rng = np.random.default_rng(seed)
    t_dev, t = sample_times(50.0, clock)
    n = len(t)
    capa = 1000.0 + 200.0 * np.sin(2 * np.pi * 0.2 * t[:, None] + np.arange(4)[None, :])
    capa += rng.normal(0.0, 3.0, (n, 4))
    acc = np.column_stack(
        [0.02 * np.sin(2 * np.pi * 0.3 * t), np.zeros(n), 1.0 + clap_signal(t, claps)]
    ) + rng.normal(0.0, 0.002, (n, 3))
    # File order: capacitance, the IMU, and a column the manifest does not mention.
    columns = {
        **dict(zip(CAPA, capa.T, strict=True)),
        **dict(zip(GLOVE_ACC, acc.T, strict=True)),
        "temperature": 30.0 + 0.01 * t,
    }
    return DeviceRecording("glove_left", t_dev, rounded(columns))


def make_raw(
    participant: str = "P01",
    session: str = "S1",
    watch: DeviceRecording | None = None,
    glove: DeviceRecording | None = None,
    labels: tuple[Segment, ...] = LABELS,
) -> RawSession:
    recordings = {
        "watch_left": watch if watch is not None else watch_recording(),
        "glove_left": glove if glove is not None else glove_recording(),
    }
    return RawSession(participant, session, recordings, labels)


def without_rows(recording: DeviceRecording, rows: np.ndarray) -> DeviceRecording:
    keep = np.ones(len(recording.time), dtype=bool)
    keep[rows] = False
    columns = {name: values[keep] for name, values in recording.columns.items()}
    return DeviceRecording(recording.device, recording.time[keep], columns)


def declared_columns(device: DeviceSpec) -> list[str]:
    """What the reader keeps of a device file, in the order the builders write it."""
    names = [c for cols in device.modalities.values() for c in cols]
    return names + [c for c in device.sync_columns if c not in names]


# --------------------------------------------------------------------------------------------
# Fixtures: one dataset per module, read-only; tests that modify copy it.


@pytest.fixture(scope="module")
def raw() -> RawSession:
    return make_raw()


@pytest.fixture(scope="module")
def dataset_none(tmp_path_factory: pytest.TempPathFactory, raw: RawSession) -> Path:
    return write_dataset(tmp_path_factory.mktemp("none") / "ds", make_manifest(), [raw], DECIMALS)


@pytest.fixture(scope="module")
def drifting_raw() -> RawSession:
    return make_raw(
        watch=watch_recording(Clock(drift=40e-6, offset=3.7)),
        glove=glove_recording(Clock(drift=-25e-6, offset=-1.25)),
    )


# --------------------------------------------------------------------------------------------
# Manifest


def test_manifest_round_trips(tmp_path: Path) -> None:
    for manifest in (
        make_manifest(),
        make_manifest("claps", exclude=("P03/S2",)),
        replace(make_manifest(), name='quote " back\\slash\ttab ünï\x01', classes=("a=b", "[x]")),
        replace(
            make_manifest(),
            rate_tolerance=0.5,
            max_gap_s=1,
            devices=(
                replace(make_manifest().devices[0], rate_tolerance=0.1, max_gap_s=0.5),
                make_manifest().devices[1],
            ),
        ),
    ):
        write_manifest(tmp_path, manifest)
        assert read_manifest(tmp_path) == manifest


def test_manifest_defaults(tmp_path: Path) -> None:
    text = (
        'format = "simgesture-recorded/1"\nname = "n"\nclasses = ["A"]\n\n'
        '[[devices]]\nname = "w"\nside = "none"\nrate_hz = 25\n\n'
        '[devices.modalities]\nacc = ["x", "y"]\n'
    )
    (tmp_path / "dataset.toml").write_text(text)
    manifest = read_manifest(tmp_path)
    assert manifest.sync_method == "none"
    assert manifest.null_label is None and manifest.sync_label is None
    assert manifest.devices == (DeviceSpec("w", "none", 25.0, {"acc": ("x", "y")}),)
    assert isinstance(manifest.devices[0].rate_hz, float)


def _manifest_data(method: str = "none") -> dict:
    return manifest_to_dict(make_manifest(method))


def _bad_manifests() -> list[tuple[str, object, str]]:
    """(case, change to the manifest mapping, expected message)."""

    def top(key, value):
        def change(d):
            d[key] = value

        return change

    def device(i, key, value):
        def change(d):
            d["devices"][i][key] = value

        return change

    def drop_sync_columns(d):
        d["sync"]["method"] = "claps"
        del d["devices"][1]["sync_columns"]

    def no_sync_label(d):
        d["sync"]["method"] = "claps"
        del d["sync_label"]

    def twin(d):
        d["devices"][1]["name"] = "watch_left"

    def shared_column(d):
        d["devices"][0]["modalities"]["gyro"] = list(ACC)

    return [
        ("unknown key", top("colour", "red"), "dataset.toml: unknown key 'colour'"),
        ("version", top("format", "simgesture-recorded/2"), "dataset.toml: format "),
        ("no classes", top("classes", []), "dataset.toml: 'classes' must not be empty"),
        ("class twice", top("classes", ["A", "A"]), "dataset.toml: 'classes': 'A' appears twice"),
        ("null is class", top("null_label", "Brake"), "dataset.toml: null_label 'Brake' must"),
        ("sync is null", top("sync_label", "Null"), "dataset.toml: null_label and sync_label"),
        ("method", top("sync", {"method": "video"}), "dataset.toml: sync.method 'video'"),
        ("sync key", top("sync", {"methd": "none"}), "dataset.toml: sync: unknown key 'methd'"),
        ("exclude", top("exclude", ["P01"]), "dataset.toml: exclude entry 'P01'"),
        ("devices", top("devices", []), "dataset.toml: 'devices' must be a non-empty"),
        ("side", device(0, "side", "up"), "dataset.toml: devices[0] (watch_left).side 'up'"),
        ("rate", device(1, "rate_hz", -50.0), "dataset.toml: devices[1] (glove_left).rate_hz"),
        ("rate text", device(1, "rate_hz", "50"), "dataset.toml: devices[1] (glove_left).rate_hz"),
        ("rate bool", device(1, "rate_hz", True), "dataset.toml: devices[1] (glove_left).rate_hz"),
        ("device key", device(0, "rate", 1.0), "dataset.toml: devices[0] (watch_left): unknown"),
        ("dotted name", device(0, "name", "a.b"), "dataset.toml: devices[0] (a.b).name 'a.b'"),
        ("no modality", device(0, "modalities", {}), "dataset.toml: devices[0] (watch_left)."),
        ("twin", twin, "dataset.toml: devices[1]: device name 'watch_left' is used twice"),
        ("claps columns", drop_sync_columns, "dataset.toml: devices[1] (glove_left): sync.method"),
        ("claps label", no_sync_label, "dataset.toml: sync.method 'claps' needs a sync_label"),
        ("shared column", shared_column, "dataset.toml: devices[0] (watch_left).modalities.gyro"),
        (
            "tolerance text",
            top("rate_tolerance", "0.5"),
            "dataset.toml: rate_tolerance must be a number, got '0.5'",
        ),
        (
            "tolerance 1",
            top("rate_tolerance", 1),
            "dataset.toml: rate_tolerance must be a fraction between 0 and 1",
        ),
        ("gap bool", top("max_gap_s", True), "dataset.toml: max_gap_s must be a number, got True"),
        (
            "device tolerance",
            device(1, "rate_tolerance", 0.0),
            "dataset.toml: devices[1] "
            "(glove_left).rate_tolerance must be a fraction between 0 and 1 (0.2 is 20 %), got 0.0",
        ),
        (
            "device gap",
            device(0, "max_gap_s", -0.5),
            "dataset.toml: devices[0] (watch_left)."
            "max_gap_s must be a positive number of seconds, got -0.5",
        ),
    ]


@pytest.mark.parametrize(("case", "change", "message"), _bad_manifests(), ids=lambda x: x)
def test_bad_manifest_is_rejected(tmp_path: Path, case: str, change, message: str) -> None:
    data = _manifest_data()
    change(data)
    (tmp_path / "dataset.toml").write_text(format_toml(data), encoding="utf-8")
    with pytest.raises(RecordedFormatError) as error:
        read_manifest(tmp_path)
    assert str(error.value).startswith(message), case


def test_invalid_or_missing_toml_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(
        RecordedFormatError, match=r"not a dataset folder: it has no dataset\.toml"
    ) as error:
        read_manifest(tmp_path)
    assert str(error.value).startswith(str(tmp_path))  # the folder, named
    (tmp_path / "dataset.toml").write_text('format = "simgesture-recorded/1"\nname = \n')
    with pytest.raises(RecordedFormatError, match=r"^dataset\.toml:2:\d+: invalid TOML"):
        read_manifest(tmp_path)


# --------------------------------------------------------------------------------------------
# Device files and labels


def test_write_then_read_is_exact(dataset_none: Path, raw: RawSession) -> None:
    manifest = read_manifest(dataset_none)
    back = read_raw_session(dataset_none, manifest, "P01", "S1")
    assert back.labels == raw.labels
    for device in manifest.devices:
        written, read = raw.recordings[device.name], back.recordings[device.name]
        assert np.array_equal(read.time, written.time)
        assert list(read.columns) == declared_columns(device)  # 'temperature' is not kept
        for name, values in read.columns.items():
            assert values.dtype == np.float64
            assert np.array_equal(values, written.columns[name]), name


def test_writing_is_deterministic(tmp_path: Path, raw: RawSession) -> None:
    first = write_dataset(tmp_path / "a", make_manifest(), [raw], DECIMALS)
    second = write_dataset(tmp_path / "b", make_manifest(), [make_raw()], DECIMALS)
    files = sorted(p.relative_to(first) for p in first.rglob("*") if p.is_file())
    assert [str(f) for f in files] == [
        "P01/S1/glove_left.csv",
        "P01/S1/labels.csv",
        "P01/S1/watch_left.csv",
        "dataset.toml",
    ]
    for name in files:
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    head = (first / "P01/S1/glove_left.csv").read_text().splitlines()[:2]
    assert head[0] == "t,cap_0,cap_1,cap_2,cap_3,accX,accY,accZ,temperature"
    assert head[1].startswith("0.000000,") and ".00000," not in head[1].split(",", 2)[1]


def test_writer_rejects_unreadable_values(tmp_path: Path, raw: RawSession) -> None:
    watch = raw.recordings["watch_left"]
    bad = DeviceRecording("watch_left", watch.time, {**watch.columns, "accelerationX": np.nan})
    with pytest.raises(ValueError, match="accelerationX"):
        write_dataset(tmp_path, make_manifest(), [make_raw(watch=bad)])
    missing = {k: v for k, v in watch.columns.items() if k != "quaternionW"}
    with pytest.raises(ValueError, match="quaternionW"):
        write_dataset(tmp_path, make_manifest(), [make_raw(watch=replace(watch, columns=missing))])


def test_quoted_csv_takes_the_slow_path_with_the_same_result(
    tmp_path: Path, dataset_none: Path
) -> None:
    root = tmp_path / "ds"
    shutil.copytree(dataset_none, root)
    path = root / "P01/S1/watch_left.csv"
    rows = list(csv.reader(path.read_text().splitlines()))
    with open(path, "w", newline="") as file:
        csv.writer(file, quoting=csv.QUOTE_ALL, lineterminator="\r\n").writerows(rows)
    manifest = read_manifest(root)
    quoted = read_raw_session(root, manifest, "P01", "S1").recordings["watch_left"]
    plain = read_raw_session(dataset_none, manifest, "P01", "S1").recordings["watch_left"]
    assert np.array_equal(quoted.time, plain.time)
    assert all(np.array_equal(quoted.columns[c], plain.columns[c]) for c in plain.columns)


def test_extra_columns_may_hold_anything(tmp_path: Path, dataset_none: Path) -> None:
    root = tmp_path / "ds"
    shutil.copytree(dataset_none, root)
    path = root / "P01/S1/glove_left.csv"
    lines = path.read_text().splitlines()
    lines[5] = lines[5].rsplit(",", 1)[0] + ",warm"
    path.write_text("\n".join(lines) + "\n")
    back = read_raw_session(root, read_manifest(root), "P01", "S1").recordings["glove_left"]
    assert "temperature" not in back.columns and len(back.time) == len(lines) - 1


def _label_studio(labels: tuple[Segment, ...]) -> list[dict]:
    results = [
        {
            "id": f"r{i}",
            "from_name": "label",
            "to_name": "ts",
            "type": "timeserieslabels",
            "origin": "manual",
            "value": {
                "start": s.start,
                "end": s.end,
                "instant": False,
                "timeserieslabels": [s.label],
            },
        }
        for i, s in enumerate(labels)
    ]
    results = results[::-2] + results[-2::-2]  # any order
    results.append({"id": "c", "type": "choices", "value": {"choices": ["good"]}})
    cancelled = {"id": 1, "was_cancelled": True, "result": results[:1]}
    return [{"id": 7, "data": {"csv": "x.csv"}, "annotations": [cancelled, {"result": results}]}]


@pytest.mark.parametrize("form", ["list", "task", "completions"])
def test_label_studio_json_reads_like_csv(
    tmp_path: Path, dataset_none: Path, raw: RawSession, form: str
) -> None:
    root = tmp_path / "ds"
    shutil.copytree(dataset_none, root)
    folder = root / "P01/S1"
    (folder / "labels.csv").unlink()
    export = _label_studio(raw.labels)
    if form == "task":
        export = export[0]
    elif form == "completions":
        export[0]["completions"] = export[0].pop("annotations")
    (folder / "labels.json").write_text(json.dumps(export, indent=2))
    manifest = read_manifest(root)
    assert read_raw_session(root, manifest, "P01", "S1").labels == raw.labels
    assert read_session(root, manifest, "P01", "S1").labels == raw.labels


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("begin,end,label\n1,2,Brake\n", r"^P01/S1/labels\.csv:1: header must be start,end,label"),
        ("start,end,label\n1,2,Brake\n3,4\n", r"^P01/S1/labels\.csv:3: expected 3 fields"),
        ("start,end,label\n1,2,Brake,x\n", r"^P01/S1/labels\.csv:2: expected 3 fields"),
        ("start,end,label\n\n1,two,Brake\n", r"^P01/S1/labels\.csv:3: column 'end': 'two' is"),
        ("start,end,label\nnan,2,Brake\n", r"^P01/S1/labels\.csv:2: column 'start': 'nan' is not"),
        ('start,end,label\n1,2,"Brake\n', r"^P01/S1/labels\.csv:2: malformed CSV"),
        ("", r"^P01/S1/labels\.csv:1: header must be"),
    ],
)
def test_malformed_labels_csv(tmp_path: Path, dataset_none: Path, text: str, message: str) -> None:
    root = tmp_path / "ds"
    shutil.copytree(dataset_none, root)
    (root / "P01/S1/labels.csv").write_text(text)
    with pytest.raises(RecordedFormatError, match=message):
        read_raw_session(root, read_manifest(root), "P01", "S1")


def test_two_label_files_or_none_are_rejected(tmp_path: Path, dataset_none: Path) -> None:
    root = tmp_path / "ds"
    shutil.copytree(dataset_none, root)
    manifest = read_manifest(root)
    (root / "P01/S1/labels.json").write_text("[]")
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/labels\.json: both labels\.csv"):
        read_raw_session(root, manifest, "P01", "S1")
    (root / "P01/S1/labels.json").write_text('[{"annotations": [{"result": [{"value": {}}]}]}]')
    (root / "P01/S1/labels.csv").unlink()
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/labels\.json: task 0, result 0: "):
        read_raw_session(root, manifest, "P01", "S1")
    (root / "P01/S1/labels.json").write_text('[{"annotations": [}]')
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/labels\.json:1:19: invalid JSON"):
        read_raw_session(root, manifest, "P01", "S1")
    (root / "P01/S1/labels.json").unlink()
    with pytest.raises(RecordedFormatError, match=r"^P01/S1: no labels file"):
        read_raw_session(root, manifest, "P01", "S1")


# --------------------------------------------------------------------------------------------
# Synchronisation and resampling


def test_method_none_is_identity_on_a_shared_grid(dataset_none: Path, raw: RawSession) -> None:
    manifest = read_manifest(dataset_none)
    session = read_session(dataset_none, manifest, "P01", "S1")
    assert session.key == "P01/S1" and session.repairs == ()
    assert session.clock_maps == {"watch_left": ClockMap(), "glove_left": ClockMap()}
    assert tuple(session.streams) == manifest.stream_ids
    for device in manifest.devices:
        recording = raw.recordings[device.name]
        for modality, columns in device.modalities.items():
            stream = session.streams[f"{device.name}.{modality}"]
            assert stream.rate_hz == device.rate_hz and stream.columns == columns
            assert stream.start == 0.0
            assert len(stream.values) == int(DURATION * device.rate_hz) + 1
            expected = np.column_stack([recording.columns[c] for c in columns])
            if modality == "quat":
                expected = expected / np.linalg.norm(expected, axis=1, keepdims=True)
            # The samples sit on the grid, so resampling gives them back (sign included).
            np.testing.assert_allclose(stream.values, expected, rtol=0, atol=1e-9)
    quat = session.streams["watch_left.quat"].values
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, rtol=0, atol=1e-12)


def test_claps_recover_offset_and_drift(drifting_raw: RawSession) -> None:
    manifest = make_manifest("claps")
    session = synchronise(drifting_raw, manifest)
    truth = {"watch_left": Clock(40e-6, 3.7), "glove_left": Clock(-25e-6, -1.25)}
    for device in manifest.devices:
        clock, rate = truth[device.name], device.rate_hz
        t_dev, t_ref = sample_times(rate, clock)
        mapped = session.clock_maps[device.name].to_reference(t_dev)
        assert np.max(np.abs(mapped - t_ref)) < 0.25 / rate, device.name
        assert session.clock_maps[device.name].scale == pytest.approx(
            1 / (1 + clock.drift), abs=3e-5
        )
    # Both devices now share the reference timeline: their clap spikes line up with the labels.
    for stream_id, rate in (("watch_left.acc", 100.0), ("glove_left.capa", 50.0)):
        stream = session.streams[stream_id]
        assert stream.rate_hz == rate
        assert math.isclose(stream.start * rate, round(stream.start * rate), abs_tol=1e-9)
    acc = session.streams["watch_left.acc"]
    peak = acc.times[np.argmax(acc.values[:, 2])]
    assert min(abs(peak - t) for t in (*START_CLAPS, *END_CLAPS)) < 0.011


def test_find_clap_bursts_is_sub_sample() -> None:
    for recording, columns, rate in (
        (watch_recording(), ACC, 100.0),
        (glove_recording(), GLOVE_ACC, 50.0),
    ):
        magnitude = np.linalg.norm(np.column_stack([recording.columns[c] for c in columns]), axis=1)
        bursts = find_clap_bursts(recording.time, magnitude, rate)
        assert len(bursts) == 2
        np.testing.assert_allclose(bursts[0], START_CLAPS, rtol=0, atol=0.15 / rate)
        np.testing.assert_allclose(bursts[1], END_CLAPS, rtol=0, atol=0.15 / rate)


def test_claps_missing_is_rejected() -> None:
    manifest = make_manifest("claps")
    quiet = make_raw(glove=glove_recording(claps=(True, False)))
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/glove_left\.csv: found 1 clap burst"):
        synchronise(quiet, manifest)
    one_label = replace(make_raw(), labels=LABELS[1:])
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/labels: sync method 'claps' needs"):
        synchronise(one_label, manifest)


def test_short_gaps_are_filled_and_reported(raw: RawSession) -> None:
    # 5 samples missing, then 1: intervals of 6 and 2 nominal ones, both beyond 1.5.
    watch = without_rows(raw.recordings["watch_left"], np.r_[1500:1505, 2000])
    session = synchronise(
        replace(raw, recordings={**raw.recordings, "watch_left": watch}), make_manifest()
    )
    assert session.repairs == (
        "P01/S1/watch_left.csv: filled 2 gaps (longest 0.060 s) by interpolation",
    )
    acc = session.streams["watch_left.acc"]
    assert len(acc.values) == 3001 and acc.start == 0.0
    gyro = session.streams["watch_left.gyro"].values
    truth = np.sin(2 * np.pi * 0.4 * np.arange(1499, 1506) / 100.0)
    np.testing.assert_allclose(gyro[1499:1506, 0], truth, rtol=0, atol=0.01)


def test_long_gap_is_rejected(raw: RawSession) -> None:
    watch = without_rows(raw.recordings["watch_left"], np.r_[1500:1550])
    gapped = replace(raw, recordings={**raw.recordings, "watch_left": watch})
    with pytest.raises(RecordedFormatError) as error:
        synchronise(gapped, make_manifest())
    assert str(error.value).startswith("P01/S1/watch_left.csv:1502: gap of 0.510 s")
    assert synchronise(gapped, make_manifest(), max_gap_s=0.6).repairs


def test_in_memory_session_is_checked(raw: RawSession) -> None:
    incomplete = replace(raw, recordings={"watch_left": raw.recordings["watch_left"]})
    with pytest.raises(RecordedFormatError, match=r"^P01/S1/glove_left\.csv: no recording"):
        synchronise(incomplete, make_manifest())


# --------------------------------------------------------------------------------------------
# Datasets


def test_sessions_are_discovered_sorted_and_excluded(tmp_path: Path) -> None:
    keys = [("P02", "S1"), ("P01", "S2"), ("P01", "S1")]
    raws = [make_raw(p, s) for p, s in keys]
    root = write_dataset(tmp_path / "ds", make_manifest(exclude=("P01/S2",)), raws, DECIMALS)
    (root / "P03" / "notes").mkdir(parents=True)  # no labels: not a session
    (root / ".cache" / "S1").mkdir(parents=True)
    shutil.copy(root / "P01/S1/labels.csv", root / ".cache/S1/labels.csv")
    manifest = read_manifest(root)
    assert discover_sessions(root, manifest) == [("P01", "S1"), ("P02", "S1")]
    seen = []
    dataset = read_dataset(root, progress=lambda done, total, key: seen.append((done, total, key)))
    assert seen == [(1, 2, "P01/S1"), (2, 2, "P02/S1")]
    assert [s.key for s in dataset.sessions] == ["P01/S1", "P02/S1"]
    assert dataset.manifest == manifest and dataset.root == str(root)
