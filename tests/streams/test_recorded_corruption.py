"""Recorded format: every corruption docs/recorded-format.md lists is rejected with a message
naming the file and, where one applies, the line — never another exception, never silent
acceptance.

Each property copies a base dataset written once per module and corrupts one thing in it.
"""

from __future__ import annotations

import csv
import io
import json
import shutil
import tempfile
import tomllib
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from simgesture.streams.recorded import (
    RecordedFormatError,
    read_manifest,
    read_raw_session,
    read_session,
)
from simgesture.streams.types import FORMAT_VERSION, DeviceRecording, RawSession
from simgesture.streams.writer import format_toml, write_dataset, write_raw_session

from .test_recorded import (
    DECIMALS,
    LABELS,
    Clock,
    declared_columns,
    glove_recording,
    make_manifest,
    make_raw,
    watch_recording,
    without_rows,
)

# Deterministic, modest and without a .hypothesis folder in the repository.
SETTINGS = settings(max_examples=20, deadline=None, derandomize=True, database=None)

DEVICES = ("watch_left", "glove_left")
RATES = {"watch_left": 100.0, "glove_left": 50.0}
CLOCKS = {"watch_left": Clock(40e-6, 3.7), "glove_left": Clock(-25e-6, -1.25)}
BUILDERS = {"watch_left": watch_recording, "glove_left": glove_recording}
LABELS_FILE = "P01/S1/labels.csv"


@pytest.fixture(scope="module")
def base_raw() -> RawSession:
    return make_raw()


@pytest.fixture(scope="module")
def base_none(tmp_path_factory: pytest.TempPathFactory, base_raw: RawSession) -> Path:
    root = tmp_path_factory.mktemp("none") / "ds"
    return write_dataset(root, make_manifest(), [base_raw], DECIMALS)


@pytest.fixture(scope="module")
def base_claps(tmp_path_factory: pytest.TempPathFactory) -> Path:
    watch = watch_recording(CLOCKS["watch_left"])
    glove = glove_recording(CLOCKS["glove_left"])
    root = tmp_path_factory.mktemp("claps") / "ds"
    return write_dataset(
        root, make_manifest("claps"), [make_raw(watch=watch, glove=glove)], DECIMALS
    )


@contextmanager
def copy_of(base: Path) -> Iterator[Path]:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "ds"
        shutil.copytree(base, root)
        yield root


def rejection(root: Path, *, synchronised: bool = False) -> str:
    """The message a reader rejects the session with (fails the test if it accepts it)."""
    manifest = read_manifest(root)
    with pytest.raises(RecordedFormatError) as error:
        if synchronised:
            read_session(root, manifest, "P01", "S1")
        else:
            read_raw_session(root, manifest, "P01", "S1")
    return str(error.value)


def edit_lines(path: Path, change: Callable[[list[str]], None]) -> None:
    lines = path.read_text().split("\n")[:-1]
    change(lines)
    path.write_text("\n".join(lines) + "\n")


def edit_labels(root: Path, change: Callable[[list[list[str]]], None]) -> None:
    path = root / LABELS_FILE
    rows = list(csv.reader(path.read_text().splitlines()))
    change(rows)
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    path.write_text(out.getvalue())


def header_of(root: Path, device: str) -> list[str]:
    return (root / f"P01/S1/{device}.csv").read_text().split("\n", 1)[0].split(",")


def replace_recording(root: Path, raw: RawSession, device: str, recording: DeviceRecording) -> None:
    changed = RawSession(
        raw.participant, raw.session, {**raw.recordings, device: recording}, raw.labels
    )
    write_raw_session(root, read_manifest(root), changed, DECIMALS)


# --------------------------------------------------------------------------------------------
# Manifest

REQUIRED_KEYS = [("format",), ("name",), ("classes",), ("devices",)] + [
    ("devices", i, key) for i in (0, 1) for key in ("name", "side", "rate_hz", "modalities")
]


@SETTINGS
@given(path=st.sampled_from(REQUIRED_KEYS))
def test_missing_manifest_key(base_none: Path, path: tuple) -> None:
    data = tomllib.loads((base_none / "dataset.toml").read_text())
    with copy_of(base_none) as root:
        if len(path) == 1:
            del data[path[0]]
            expected = f"dataset.toml: missing key '{path[0]}'"
        else:
            _, i, key = path
            device = data["devices"][i]
            where = f"devices[{i}]" if key == "name" else f"devices[{i}] ({device['name']})"
            del device[key]
            expected = f"dataset.toml: {where}: missing key '{key}'"
        (root / "dataset.toml").write_text(format_toml(data), encoding="utf-8")
        with pytest.raises(RecordedFormatError) as error:
            read_manifest(root)
    assert str(error.value) == expected


@SETTINGS
@given(
    version=st.one_of(
        st.text(st.characters(exclude_categories=("Cs",)), max_size=30),
        st.integers(),
        st.lists(st.text(max_size=3), max_size=2),
    ).filter(lambda v: v != FORMAT_VERSION)
)
def test_unknown_format_version(base_none: Path, version: object) -> None:
    data = tomllib.loads((base_none / "dataset.toml").read_text())
    data["format"] = version
    with copy_of(base_none) as root:
        (root / "dataset.toml").write_text(format_toml(data), encoding="utf-8")
        with pytest.raises(RecordedFormatError) as error:
            read_manifest(root)
    assert str(error.value) == (
        f"dataset.toml: format {version!r} is not supported (expected {FORMAT_VERSION!r})"
    )


# --------------------------------------------------------------------------------------------
# Device files


@SETTINGS
@given(device=st.sampled_from(DEVICES))
def test_missing_device_file(base_none: Path, device: str) -> None:
    with copy_of(base_none) as root:
        (root / f"P01/S1/{device}.csv").unlink()
        message = rejection(root)
    assert message.startswith(f"P01/S1/{device}.csv: missing device file")


@st.composite
def device_and_column(draw: st.DrawFn) -> tuple[str, str]:
    device = draw(st.sampled_from(DEVICES))
    spec = make_manifest().device(device)
    return device, draw(st.sampled_from([spec.time_column, *declared_columns(spec)]))


@SETTINGS
@given(target=device_and_column(), suffix=st.sampled_from(["_", "2", " x"]))
def test_missing_declared_column(base_none: Path, target: tuple[str, str], suffix: str) -> None:
    device, column = target
    with copy_of(base_none) as root:

        def rename(lines: list[str]) -> None:
            names = lines[0].split(",")
            names[names.index(column)] += suffix
            lines[0] = ",".join(names)

        edit_lines(root / f"P01/S1/{device}.csv", rename)
        message = rejection(root)
    assert message == f"P01/S1/{device}.csv:1: missing column '{column}'"


BAD_CELLS = [
    "abc",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "",
    " ",
    "1.2.3",
    "0x1F",
    "1e999",
    "1_000",
    "½",
    "١",
]


@SETTINGS
@given(target=device_and_column(), row=st.floats(0, 1), cell=st.sampled_from(BAD_CELLS))
def test_bad_value(base_none: Path, target: tuple[str, str], row: float, cell: str) -> None:
    device, column = target
    with copy_of(base_none) as root:
        path = root / f"P01/S1/{device}.csv"
        position = header_of(root, device).index(column)
        line = 0

        def corrupt(lines: list[str]) -> None:
            nonlocal line
            line = 2 + round(row * (len(lines) - 2))  # 1-based; header is line 1
            fields = lines[line - 1].split(",")
            fields[position] = cell
            lines[line - 1] = ",".join(fields)

        edit_lines(path, corrupt)
        message = rejection(root)
    problem = (
        "is not a finite number"
        if cell in ("nan", "NaN", "inf", "-inf", "1e999")
        else ("is not a number")
    )
    assert message.startswith(f"P01/S1/{device}.csv:{line}: column '{column}': ")
    assert message.endswith(problem)


@SETTINGS
@given(device=st.sampled_from(DEVICES), row=st.floats(0, 1), back=st.floats(0, 2))
def test_time_not_increasing(base_none: Path, device: str, row: float, back: float) -> None:
    with copy_of(base_none) as root:
        line = 0

        def corrupt(lines: list[str]) -> None:
            nonlocal line
            line = 3 + round(row * (len(lines) - 3))  # a data row that has a previous one
            previous = float(lines[line - 2].split(",", 1)[0])
            fields = lines[line - 1].split(",")
            fields[0] = f"{previous - back:.6f}"
            lines[line - 1] = ",".join(fields)

        edit_lines(root / f"P01/S1/{device}.csv", corrupt)
        message = rejection(root)
    assert message.startswith(f"P01/S1/{device}.csv:{line}: time ")
    assert "does not increase" in message


@SETTINGS
@given(
    device=st.sampled_from(DEVICES),
    factor=st.one_of(st.floats(0.4, 0.75), st.floats(1.3, 2.5)),
)
def test_rate_far_off(base_none: Path, base_raw: RawSession, device: str, factor: float) -> None:
    recording = base_raw.recordings[device]
    n = round((len(recording.time) - 1) * factor) + 1
    time = np.round(np.linspace(recording.time[0], recording.time[-1], n), 6)
    columns = {
        name: np.round(np.interp(time, recording.time, values), DECIMALS[name])
        for name, values in recording.columns.items()
    }
    with copy_of(base_none) as root:
        replace_recording(root, base_raw, device, DeviceRecording(device, time, columns))
        message = rejection(root, synchronised=True)
    prefix = f"P01/S1/{device}.csv: measured sample rate "
    assert message.startswith(prefix) and " Hz is more than 20% off the declared" in message
    measured = float(message.removeprefix(prefix).split(" ", 1)[0])
    assert measured == pytest.approx(RATES[device] * factor, rel=0.01)


@SETTINGS
@given(device=st.sampled_from(DEVICES), start=st.floats(2, 25), length=st.floats(0.3, 3))
def test_gap_too_long(
    base_none: Path, base_raw: RawSession, device: str, start: float, length: float
) -> None:
    recording = base_raw.recordings[device]
    rows = np.flatnonzero((recording.time > start) & (recording.time < start + length))
    gapped = without_rows(recording, rows)
    with copy_of(base_none) as root:
        replace_recording(root, base_raw, device, gapped)
        message = rejection(root, synchronised=True)
    after = int(rows[0])  # index, in the gapped file, of the first sample after the gap
    gap = gapped.time[after] - gapped.time[after - 1]
    assert message.startswith(f"P01/S1/{device}.csv:{after + 2}: gap of {gap:.3f} s ")


# --------------------------------------------------------------------------------------------
# Labels

ROWS = len(LABELS)


@SETTINGS
@given(
    row=st.integers(0, ROWS - 1),
    label=st.text(st.characters(categories=("L", "N", "Zs")), max_size=12).filter(
        lambda s: s not in make_manifest().labels
    ),
)
def test_label_not_in_vocabulary(base_none: Path, row: int, label: str) -> None:
    with copy_of(base_none) as root:
        edit_labels(root, lambda rows: rows[row + 1].__setitem__(2, label))
        message = rejection(root)
    assert message == f"{LABELS_FILE}:{row + 2}: label {label!r} is not in the vocabulary"


@SETTINGS
@given(row=st.integers(0, ROWS - 1), back=st.floats(0, 3))
def test_end_not_after_start(base_none: Path, row: int, back: float) -> None:
    with copy_of(base_none) as root:
        end = LABELS[row].start - back
        edit_labels(root, lambda rows: rows[row + 1].__setitem__(1, repr(end)))
        message = rejection(root)
    assert message.startswith(f"{LABELS_FILE}:{row + 2}: end {end!r} is not after start ")


@SETTINGS
@given(row=st.integers(0, ROWS - 2), into=st.floats(0.001, 4))
def test_overlapping_labels(base_none: Path, row: int, into: float) -> None:
    with copy_of(base_none) as root:
        end = LABELS[row + 1].start + into
        edit_labels(root, lambda rows: rows[row + 1].__setitem__(1, repr(end)))
        message = rejection(root)
    assert message.startswith(f"{LABELS_FILE}:{row + 3}: segment {LABELS[row + 1].label!r} ")
    assert f"overlaps {LABELS[row].label!r}" in message and f"({LABELS_FILE}:{row + 2})" in message


@SETTINGS
@given(how=st.sampled_from(["early", "late", "after"]), by=st.floats(0.05, 5))
def test_label_outside_the_recording(base_none: Path, how: str, by: float) -> None:
    with copy_of(base_none) as root:

        def corrupt(rows: list[list[str]]) -> None:
            if how == "early":
                rows[1][0] = repr(-by)
            elif how == "late":
                rows[-1][1] = repr(30.0 + by)
            else:
                rows.append([repr(30.0 + by), repr(31.0 + by), "Brake"])

        edit_labels(root, corrupt)
        message = rejection(root)
    line = {"early": 2, "late": ROWS + 1, "after": ROWS + 2}[how]
    assert message.startswith(f"{LABELS_FILE}:{line}: segment ")
    assert "lies outside the recording" in message


@SETTINGS
@given(by=st.floats(0.05, 5))
def test_label_outside_the_synchronised_recording(base_claps: Path, by: float) -> None:
    with copy_of(base_claps) as root:
        edit_labels(root, lambda rows: rows.append([repr(30.0 + by), repr(31.0 + by), "Brake"]))
        message = rejection(root, synchronised=True)
    assert message.startswith(f"{LABELS_FILE}: segment 'Brake' {30.0 + by!r}–")
    assert "lies outside the recording" in message


@SETTINGS
@given(
    what=st.sampled_from((*DEVICES, "labels")),
    keep=st.sampled_from([(False, True), (True, False), (False, False)]),
)
def test_claps_missing(base_claps: Path, what: str, keep: tuple[bool, bool]) -> None:
    with copy_of(base_claps) as root:
        if what == "labels":
            first, last = 1, ROWS  # the two Clap rows

            def drop(rows: list[list[str]]) -> None:
                for i in sorted(
                    (r for r, k in zip((first, last), keep, strict=True) if not k), reverse=True
                ):
                    del rows[i]

            edit_labels(root, drop)
        else:
            manifest = read_manifest(root)
            raw = read_raw_session(root, manifest, "P01", "S1")
            replace_recording(root, raw, what, BUILDERS[what](CLOCKS[what], claps=keep))
        message = rejection(root, synchronised=True)
    if what == "labels":
        assert message.startswith(f"{LABELS_FILE}: sync method 'claps' needs at least two 'Clap'")
    else:
        assert message.startswith(f"P01/S1/{what}.csv: found {sum(keep)} clap burst")


# --------------------------------------------------------------------------------------------
# Anything else: whatever is mutated, the reader accepts the data or names a file.

MUTATION_CHARS = list(',.-+e0123456789\n" xa#[]=')


@SETTINGS
@given(
    target=st.sampled_from(
        ["P01/S1/watch_left.csv", "P01/S1/glove_left.csv", LABELS_FILE, "dataset.toml"]
    ),
    where=st.floats(0, 1),
    how=st.sampled_from(["delete", "insert", "replace", "truncate"]),
    char=st.sampled_from(MUTATION_CHARS),
)
def test_any_mutation_is_read_or_rejected_naming_a_file(
    base_none: Path, target: str, where: float, how: str, char: str
) -> None:
    with copy_of(base_none) as root:
        path = root / target
        text = path.read_text()
        i = round(where * (len(text) - 1))
        text = {
            "delete": text[:i] + text[i + 1 :],
            "insert": text[:i] + char + text[i:],
            "replace": text[:i] + char + text[i + 1 :],
            "truncate": text[:i],
        }[how]
        path.write_text(text)
        try:
            session = read_session(root, read_manifest(root), "P01", "S1")
        except RecordedFormatError as error:
            assert str(error).startswith(("dataset.toml", "P01/S1/")), str(error)
        else:
            assert set(session.streams) == set(make_manifest().stream_ids)


LABEL_STUDIO_BREAKS = [
    ("annotations", None),
    ("result", None),
    ("value", None),
    ("value", "text"),
    ("start", None),
    ("start", "1.0"),
    ("end", None),
    ("end", True),
    ("timeserieslabels", None),
    ("timeserieslabels", []),
    ("timeserieslabels", ["Brake", "Null"]),
    ("timeserieslabels", ["Jump"]),
]


@SETTINGS
@given(result=st.integers(0, ROWS - 1), change=st.sampled_from(LABEL_STUDIO_BREAKS))
def test_bad_label_studio_export(base_none: Path, result: int, change: tuple) -> None:
    key, value = change
    task = {
        "annotations": [
            {
                "result": [
                    {
                        "type": "timeserieslabels",
                        "value": {"start": s.start, "end": s.end, "timeserieslabels": [s.label]},
                    }
                    for s in LABELS
                ]
            }
        ]
    }
    holder = {
        "annotations": task,
        "result": task["annotations"][0],
        "value": task["annotations"][0]["result"][result],
    }.get(key, task["annotations"][0]["result"][result]["value"])
    if value is None:
        del holder[key]
    else:
        holder[key] = value
    with copy_of(base_none) as root:
        (root / LABELS_FILE).unlink()
        (root / "P01/S1/labels.json").write_text(json.dumps([task]))
        message = rejection(root)
    at = "P01/S1/labels.json: task 0"
    assert message.startswith(
        at if key in ("annotations", "result") else f"{at}, result {result}: "
    )
