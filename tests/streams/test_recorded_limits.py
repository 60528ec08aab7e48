"""Recorded format: a sensor value no wearable can read is rejected naming file:line:column, and
an ``exclude`` entry that names no session is an error, not silently ignored."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from simgesture.streams.recorded import (
    MAX_MAGNITUDE,
    RecordedFormatError,
    discover_sessions,
    read_dataset,
    read_manifest,
    read_raw_session,
)
from simgesture.streams.writer import write_dataset, write_manifest

from .test_recorded import DECIMALS, make_manifest, make_raw


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("limits") / "ds"
    return write_dataset(root, make_manifest(), [make_raw()], DECIMALS)


@pytest.fixture
def root(dataset: Path, tmp_path: Path) -> Path:
    """A copy of the dataset to corrupt."""
    return Path(shutil.copytree(dataset, tmp_path / "ds"))


def with_cell(root: Path, device: str, line: int, column: str, cell: str) -> int:
    """Put ``cell`` into ``column`` on ``line`` (1-based) of a device file; returns the
    column's 1-based position."""
    path = root / f"P01/S1/{device}.csv"
    lines = path.read_text().split("\n")
    position = lines[0].split(",").index(column)
    fields = lines[line - 1].split(",")
    fields[position] = cell
    lines[line - 1] = ",".join(fields)
    path.write_text("\n".join(lines))
    return position + 1


@pytest.mark.parametrize(
    "device, column, line, cell",
    [
        ("watch_left", "accelerationX", 40, "1e300"),
        ("watch_left", "quaternionW", 2, "-2e6"),
        ("glove_left", "cap_2", 1500, "1000001"),
        ("glove_left", "accY", 7, '"1e300"'),  # a quoted cell goes the slow way
    ],
)
def test_a_non_physical_value_names_file_line_and_column(root, device, column, line, cell):
    position = with_cell(root, device, line, column, cell)
    with pytest.raises(RecordedFormatError) as error:
        read_raw_session(root, read_manifest(root), "P01", "S1")
    assert str(error.value) == (
        f"P01/S1/{device}.csv:{line}:{position}: column {column!r}: "
        f"{float(cell.strip(chr(34)))!r} is not a physical reading (beyond ±1,000,000)"
    )


def test_values_up_to_the_limit_are_kept(root):
    with_cell(root, "watch_left", 40, "accelerationX", repr(-MAX_MAGNITUDE))
    raw = read_raw_session(root, read_manifest(root), "P01", "S1")
    assert raw.recordings["watch_left"].columns["accelerationX"][38] == -MAX_MAGNITUDE


@pytest.mark.parametrize("entry", ["P01/S9", "P09/S1", "p01/S1"])
def test_an_exclude_entry_naming_no_session_is_an_error(root, entry):
    write_manifest(root, make_manifest(exclude=("P01/S1", entry)))
    message = f"dataset.toml: exclude entry {entry!r} names no session"
    with pytest.raises(RecordedFormatError, match=message):
        discover_sessions(root, read_manifest(root))
    with pytest.raises(RecordedFormatError, match=message):
        read_dataset(root)


def test_an_exclude_entry_naming_a_session_leaves_it_out(root):
    write_manifest(root, make_manifest(exclude=("P01/S1",)))
    assert discover_sessions(root, read_manifest(root)) == []
