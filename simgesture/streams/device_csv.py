"""One device's file of a recorded session, ``<device>.csv``: its header, its cells as numbers
and its times, read into a ``DeviceRecording`` (docs/recorded-format.md, "Device files")."""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path

import numpy as np

from simgesture.streams.errors import fail as _fail
from simgesture.streams.errors import number_text as _num
from simgesture.streams.text_files import parse_number, read_text
from simgesture.streams.types import DeviceRecording, DeviceSpec

MAX_MAGNITUDE = 1e6  # no wearable sensor reads beyond this, in any unit


def _split_lines(text: str) -> list[str]:
    if "\r" in text:
        text = text.replace("\r\n", "\n")
    lines = text.split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    return lines


def read_device_csv(path: Path, where: str, device: DeviceSpec) -> DeviceRecording:
    """The samples of ``device`` from ``path`` (``where`` in errors): its columns present once,
    every cell a finite number within ``MAX_MAGNITUDE``, times increasing."""
    if not path.is_file():
        raise _fail(where, f"missing device file (device {device.name!r} is in dataset.toml)")
    text = read_text(path, where)
    lines = _split_lines(text)
    if not lines:
        raise _fail(where, "the file is empty (expected a header row)")
    try:
        header = [name.strip() for name in next(csv.reader([lines[0]], strict=True))]
    except (csv.Error, StopIteration) as error:
        raise _fail(f"{where}:1", f"unreadable header ({error})") from None

    wanted = [device.time_column]
    for columns in device.modalities.values():
        wanted.extend(columns)
    wanted.extend(c for c in device.sync_columns if c not in wanted)
    positions: dict[str, int] = {}
    for i, name in enumerate(header):
        if name in wanted:
            if name in positions:
                raise _fail(f"{where}:1", f"column {name!r} appears twice in the header")
            positions[name] = i
    missing = [c for c in wanted if c not in positions]
    if missing:
        names = ", ".join(repr(c) for c in missing)
        raise _fail(f"{where}:1", f"missing column{'s' if len(missing) > 1 else ''} {names}")

    usecols = sorted(positions.values())  # file order
    names = [header[i] for i in usecols]
    body = lines[1:]
    if len(body) < 2:
        raise _fail(where, f"needs at least 2 data rows, found {len(body)}")
    values = None if '"' in text else _parse_fast(body, len(header), usecols)
    if values is None:
        values = _parse_slow(body, len(header), usecols, names, where)
    _check_magnitudes(values, names, usecols, device.time_column, where)

    time = np.ascontiguousarray(values[:, names.index(device.time_column)])
    steps = np.diff(time)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0]) + 1  # data row that fails to increase
        raise _fail(
            f"{where}:{i + 2}",
            f"time {_num(time[i])} does not increase (line {i + 1} has {_num(time[i - 1])})",
        )
    columns = {
        name: np.ascontiguousarray(values[:, j])
        for j, name in enumerate(names)
        if name != device.time_column
    }
    return DeviceRecording(device=device.name, time=time, columns=columns)


def _check_magnitudes(
    values: np.ndarray, names: list[str], usecols: list[int], time_column: str, where: str
) -> None:
    """No sensor value beyond ``MAX_MAGNITUDE`` (the first one, row-major, is reported)."""
    data = [j for j, name in enumerate(names) if name != time_column]
    beyond = np.abs(values[:, data]) > MAX_MAGNITUDE
    if not beyond.any():
        return
    row, k = np.unravel_index(int(np.argmax(beyond)), beyond.shape)
    j = data[k]
    raise _fail(
        f"{where}:{row + 2}:{usecols[j] + 1}",
        f"column {names[j]!r}: {_num(values[row, j])} is not a physical reading "
        f"(beyond ±{MAX_MAGNITUDE:,.0f})",
    )


def _parse_fast(body: list[str], n_fields: int, usecols: list[int]) -> np.ndarray | None:
    """All rows parsed by numpy, or None if anything is off (the slow path then says what)."""
    commas = n_fields - 1
    counts = [line.count(",") for line in body]
    if counts.count(commas) != len(counts):
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            values = np.loadtxt(
                body, delimiter=",", usecols=usecols, dtype=np.float64, ndmin=2, comments=None
            )
    except ValueError:
        return None
    if values.shape != (len(body), len(usecols)) or not np.isfinite(values).all():
        return None
    return values


def _parse_slow(
    body: list[str], n_fields: int, usecols: list[int], names: list[str], where: str
) -> np.ndarray:
    """Parse cell by cell and report the first bad one (row-major, file order)."""
    values = np.empty((len(body), len(usecols)))
    for row, line in enumerate(body):
        at = f"{where}:{row + 2}"
        if not line.strip():
            raise _fail(at, "empty line")
        if '"' in line:
            try:
                fields = next(csv.reader([line], strict=True))
            except csv.Error as error:
                raise _fail(at, f"malformed CSV ({error})") from None
        else:
            fields = line.split(",")
        if len(fields) != n_fields:
            raise _fail(at, f"expected {n_fields} fields as in the header, found {len(fields)}")
        for j, position in enumerate(usecols):
            cell = fields[position]
            number = parse_number(cell)
            if number is None:
                raise _fail(at, f"column {names[j]!r}: {cell!r} is not a number")
            if not math.isfinite(number):
                raise _fail(at, f"column {names[j]!r}: {cell.strip()!r} is not a finite number")
            values[row, j] = number
    return values
