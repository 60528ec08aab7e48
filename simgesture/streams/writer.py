"""Writing datasets in the on-disk *recorded* format: ``dataset.toml``, device CSVs, labels.

Output is deterministic (same input, same bytes). Device columns are written with a fixed number
of decimals per column (``decimals``, default 6, integers at 0), so a value already rounded with
``np.round(x, d)`` reads back bit-for-bit. Label times are written as the shortest text that
reads back exactly. Lines end in ``\\n``; text is UTF-8.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Callable, Iterable, Mapping, Sized
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import write_text
from simgesture.streams.manifest import MANIFEST_FILE
from simgesture.streams.text_files import PathLike
from simgesture.streams.types import (
    DEFAULT_MAX_GAP_S,
    DEFAULT_RATE_TOLERANCE,
    DeviceRecording,
    DeviceSpec,
    Manifest,
    RawSession,
)

DEFAULT_DECIMALS = 6


def write_dataset(
    root: PathLike,
    manifest: Manifest,
    raw_sessions: Iterable[RawSession],
    decimals: Mapping[str, int] | None = None,
    progress: Callable[[int, int | None, str], None] | None = None,
) -> Path:
    """Write the manifest and every session under ``root``; returns the root.
    ``progress(done, total or None, key)`` after each session."""
    base = write_manifest(root, manifest).parent
    total = len(raw_sessions) if isinstance(raw_sessions, Sized) else None
    for done, raw in enumerate(raw_sessions, start=1):
        write_raw_session(base, manifest, raw, decimals)
        if progress is not None:
            progress(done, total, f"{raw.participant}/{raw.session}")
    return base


def write_manifest(root: PathLike, manifest: Manifest) -> Path:
    """Write ``<root>/dataset.toml`` (creating ``root``); returns the file's path."""
    base = Path(root)
    base.mkdir(parents=True, exist_ok=True)
    path = base / MANIFEST_FILE
    _write(path, format_toml(manifest_to_dict(manifest)))
    return path


def write_raw_session(
    root: PathLike,
    manifest: Manifest,
    raw: RawSession,
    decimals: Mapping[str, int] | None = None,
) -> Path:
    """Write ``<root>/<participant>/<session>/``: one ``<device>.csv`` each and ``labels.csv``.

    A device file holds the time column, then the recording's columns in their order.
    ``decimals`` maps a column name to its number of decimals (default 6, time included).
    Returns the session folder."""
    places = dict(decimals or {})
    for column, d in places.items():
        if isinstance(d, bool) or not isinstance(d, int) or not 0 <= d <= 15:
            raise ValueError(f"decimals[{column!r}] must be an integer 0..15, got {d!r}")
    folder = Path(root) / raw.participant / raw.session
    unknown = sorted(set(raw.recordings) - {d.name for d in manifest.devices})
    if unknown:
        raise ValueError(f"{raw.key}: recordings {unknown} are not devices of the manifest")
    texts = {}
    for device in manifest.devices:
        where = f"{raw.key}/{device.name}.csv"
        recording = raw.recordings.get(device.name)
        if recording is None:
            raise ValueError(f"{where}: the session has no recording for device {device.name!r}")
        texts[f"{device.name}.csv"] = device_csv(recording, device, places, where)
    texts["labels.csv"] = labels_csv(raw)
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        _write(folder / name, text)
    return folder


def device_csv(
    recording: DeviceRecording,
    device: DeviceSpec,
    decimals: Mapping[str, int] | None = None,
    where: str = "device file",
) -> str:
    """The text of one device file."""
    places = decimals or {}
    time = np.asarray(recording.time, dtype=np.float64)
    names = [device.time_column, *recording.columns]
    if device.time_column in recording.columns:
        raise ValueError(f"{where}: column {device.time_column!r} is also the time column")
    declared = [c for cols in device.modalities.values() for c in cols] + list(device.sync_columns)
    missing = [c for c in declared if c not in recording.columns]
    if missing:
        raise ValueError(f"{where}: the recording lacks declared columns {missing}")
    arrays = [time] + [np.asarray(v, dtype=np.float64) for v in recording.columns.values()]
    for name, values in zip(names, arrays, strict=True):
        if values.shape != time.shape or time.ndim != 1:
            raise ValueError(f"{where}: column {name!r} has shape {values.shape}, not {time.shape}")
        if not np.isfinite(values).all():
            raise ValueError(f"{where}: column {name!r} holds NaN or infinite values")
    digits = [places.get(name, DEFAULT_DECIMALS) for name in names]
    steps = np.diff(np.round(time, digits[0]))
    if len(time) < 2 or (steps <= 0).any():
        raise ValueError(
            f"{where}: time must hold 2 or more strictly increasing samples at {digits[0]} decimals"
        )
    row_format = ",".join(f"%.{d}f" for d in digits)
    rows = [row_format % tuple(row) for row in np.column_stack(arrays).tolist()]
    return _csv_line(names) + "\n".join(rows) + "\n"


def labels_csv(raw: RawSession) -> str:
    """The text of ``labels.csv`` (segments in the session's order)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(("start", "end", "label"))
    for segment in raw.labels:
        for name in ("start", "end"):
            if not math.isfinite(getattr(segment, name)):
                raise ValueError(f"{raw.key}/labels.csv: segment {segment} has a non-finite {name}")
        writer.writerow((repr(float(segment.start)), repr(float(segment.end)), segment.label))
    return out.getvalue()


def manifest_to_dict(manifest: Manifest) -> dict[str, Any]:
    """The manifest as the plain mapping ``dataset.toml`` holds."""
    data: dict[str, Any] = {
        "format": manifest.format,
        "name": manifest.name,
        "classes": list(manifest.classes),
    }
    if manifest.null_label is not None:
        data["null_label"] = manifest.null_label
    if manifest.sync_label is not None:
        data["sync_label"] = manifest.sync_label
    if manifest.exclude:
        data["exclude"] = list(manifest.exclude)
    # The defaults stay implicit, so that manifests without the keys are written as before.
    if manifest.rate_tolerance != DEFAULT_RATE_TOLERANCE:
        data["rate_tolerance"] = float(manifest.rate_tolerance)
    if manifest.max_gap_s != DEFAULT_MAX_GAP_S:
        data["max_gap_s"] = float(manifest.max_gap_s)
    data["sync"] = {"method": manifest.sync_method}
    devices = []
    for device in manifest.devices:
        item: dict[str, Any] = {
            "name": device.name,
            "side": device.side,
            "rate_hz": float(device.rate_hz),
            "time_column": device.time_column,
        }
        if device.sync_columns:
            item["sync_columns"] = list(device.sync_columns)
        if device.rate_tolerance is not None:
            item["rate_tolerance"] = float(device.rate_tolerance)
        if device.max_gap_s is not None:
            item["max_gap_s"] = float(device.max_gap_s)
        item["modalities"] = {m: list(cols) for m, cols in device.modalities.items()}
        devices.append(item)
    data["devices"] = devices
    if manifest.provenance:
        data["provenance"] = dict(manifest.provenance)
    return data


def format_toml(data: Mapping[str, Any]) -> str:
    """TOML text for a mapping of strings, numbers, booleans, lists, tables and arrays of tables.

    In each table its plain values come first, then sub-tables, then arrays of tables."""
    lines: list[str] = []
    _toml_table(data, (), lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _toml_table(table: Mapping[str, Any], path: tuple[str, ...], lines: list[str]) -> None:
    def is_table_array(v: Any) -> bool:
        return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)

    for key, value in table.items():
        if not isinstance(value, Mapping) and not is_table_array(value):
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in table.items():
        if isinstance(value, Mapping):
            lines.extend(["", f"[{'.'.join(_toml_key(k) for k in (*path, key))}]"])
            _toml_table(value, (*path, key), lines)
    for key, value in table.items():
        if is_table_array(value):
            for item in value:
                lines.extend(["", f"[[{'.'.join(_toml_key(k) for k in (*path, key))}]]"])
                _toml_table(item, (*path, key), lines)


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else _toml_string(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, list | tuple):
        if any(isinstance(v, Mapping) for v in value):
            raise ValueError("format_toml: a list mixing tables and values cannot be written")
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise ValueError(f"format_toml: cannot write a value of type {type(value).__name__}")


_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _csv_line(fields: Iterable[str]) -> str:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(fields)
    return out.getvalue()


def _write(path: Path, text: str) -> None:
    write_text(path, text)
