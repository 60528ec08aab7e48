"""Reading datasets in the on-disk *recorded* format (``dataset.toml`` + CSV, specified in
docs/recorded-format.md).

Public API: ``read_manifest``, ``discover_sessions``, ``read_raw_session``, ``read_session``,
``read_dataset``, ``RecordedFormatError``, and (from ``synchronise`` and ``claps``, re-exported)
``synchronise`` and ``find_clap_bursts``.

Conventions
- Errors: every rejection is a ``RecordedFormatError`` whose message starts with the file's path
  relative to the dataset root, then ``:line`` where one applies (1-based file line; the header is
  line 1), then the problem: ``P01/S1/watch_left.csv:1234: column 'accelerationX': 'abc' is not
  a number``.
- Synchronisation, the resampling grid, the timing limits (``rate_tolerance``, ``max_gap_s``),
  repairs and the recording span: see ``synchronise``; clap detection and anchoring: see
  ``claps``.
- Bad sessions: ``read_dataset(..., skip_bad_sessions=True)`` leaves out each session it would
  reject and keeps the message in ``Dataset.skipped``.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import tomllib
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.streams.claps import find_clap_bursts
from simgesture.streams.errors import RecordedFormatError
from simgesture.streams.errors import fail as _fail
from simgesture.streams.errors import number_text as _num
from simgesture.streams.synchronise import check_inside, common_span, limit_problem, synchronise
from simgesture.streams.types import (
    FORMAT_VERSION,
    SIDES,
    SYNC_METHODS,
    Dataset,
    DeviceRecording,
    DeviceSpec,
    Manifest,
    RawSession,
    Segment,
    Session,
)

__all__ = [
    "RecordedFormatError",
    "discover_sessions",
    "find_clap_bursts",
    "read_dataset",
    "read_manifest",
    "read_raw_session",
    "read_session",
    "synchronise",
]

PathLike = str | os.PathLike[str]

MANIFEST_FILE = "dataset.toml"
LABEL_FILES = ("labels.csv", "labels.json")
LABELS_HEADER = ("start", "end", "label")
MAX_MAGNITUDE = 1e6  # no wearable sensor reads beyond this, in any unit


# --------------------------------------------------------------------------------------------
# Manifest

_LIMIT_KEYS = ("rate_tolerance", "max_gap_s")
_TOP_KEYS = (
    "format",
    "name",
    "classes",
    "null_label",
    "sync_label",
    "exclude",
    *_LIMIT_KEYS,
    "sync",
    "devices",
    "provenance",
)
_TOP_REQUIRED = ("format", "name", "classes", "devices")
_DEVICE_KEYS = (
    "name",
    "side",
    "rate_hz",
    "time_column",
    "sync_columns",
    *_LIMIT_KEYS,
    "modalities",
)
_DEVICE_REQUIRED = ("name", "side", "rate_hz", "modalities")
_SYNC_KEYS = ("method",)


def read_manifest(root: PathLike) -> Manifest:
    """Read and validate ``<root>/dataset.toml``."""
    _check_dataset_folder(Path(root))
    text = _read_text(Path(root) / MANIFEST_FILE, MANIFEST_FILE)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        message = str(error)
        at = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", message)
        if at:
            where = f"{MANIFEST_FILE}:{at[1]}:{at[2]}"
            raise _fail(where, f"invalid TOML: {message[: at.start()]}") from None
        raise _fail(MANIFEST_FILE, f"invalid TOML: {message}") from None
    return _manifest_from_dict(data)


def _check_dataset_folder(root: Path) -> None:
    """A folder that holds a manifest, or an error naming the folder and what it lacks."""
    if not root.is_dir():
        raise _fail(str(root), "dataset folder not found")
    if not (root / MANIFEST_FILE).exists():
        raise _fail(
            str(root),
            f"not a dataset folder: it has no {MANIFEST_FILE} (a dataset "
            f"folder holds {MANIFEST_FILE}, the manifest, and a "
            "<participant>/<session>/ folder of device CSVs and labels per "
            "session; simgesture synth or import-dataset writes one)",
        )


def _manifest_from_dict(data: dict[str, Any]) -> Manifest:
    def fail(problem: str) -> RecordedFormatError:
        return _fail(MANIFEST_FILE, problem)

    # The version comes first: a newer format may legitimately have other keys.
    if "format" not in data:
        raise fail("missing key 'format'")
    if data["format"] != FORMAT_VERSION:
        raise fail(f"format {data['format']!r} is not supported (expected {FORMAT_VERSION!r})")
    _check_keys(data, _TOP_KEYS, _TOP_REQUIRED, "", fail)

    name = _text(data["name"], "'name'", fail)
    classes = _texts(data["classes"], "'classes'", fail, nonempty=True)
    null_label = _text(data["null_label"], "'null_label'", fail) if "null_label" in data else None
    sync_label = _text(data["sync_label"], "'sync_label'", fail) if "sync_label" in data else None
    for key, label in (("null_label", null_label), ("sync_label", sync_label)):
        if label is not None and label in classes:
            raise fail(f"{key} {label!r} must not also be one of the classes")
    if null_label is not None and null_label == sync_label:
        raise fail(f"null_label and sync_label must differ, both are {null_label!r}")

    exclude = _texts(data.get("exclude", []), "'exclude'", fail, nonempty=False)
    for item in exclude:
        parts = item.split("/")
        if len(parts) != 2 or not all(parts):
            raise fail(f"exclude entry {item!r} must be 'participant/session'")

    sync = data.get("sync", {})
    if not isinstance(sync, dict):
        raise fail(f"'sync' must be a table, got {sync!r}")
    _check_keys(sync, _SYNC_KEYS, (), "sync: ", fail)
    method = sync.get("method", "none")
    if method not in SYNC_METHODS:
        raise fail(f"sync.method {method!r} must be one of {', '.join(SYNC_METHODS)}")

    devices_data = data["devices"]
    if not isinstance(devices_data, list) or not devices_data:
        raise fail("'devices' must be a non-empty array of tables ([[devices]])")
    devices = tuple(_device_from_dict(item, i, fail) for i, item in enumerate(devices_data))
    names = [d.name for d in devices]
    for i, device_name in enumerate(names):
        if device_name in names[:i]:
            raise fail(f"devices[{i}]: device name {device_name!r} is used twice")

    if method == "claps":
        if sync_label is None:
            raise fail("sync.method 'claps' needs a sync_label")
        for i, device in enumerate(devices):
            if not device.sync_columns:
                raise fail(f"devices[{i}] ({device.name}): sync.method 'claps' needs sync_columns")

    provenance = data.get("provenance", {})
    if not isinstance(provenance, dict) or not all(isinstance(v, str) for v in provenance.values()):
        raise fail(f"'provenance' must be a table of strings, got {provenance!r}")
    return Manifest(
        name=name,
        classes=classes,
        devices=devices,
        null_label=null_label,
        sync_label=sync_label,
        exclude=exclude,
        sync_method=method,
        format=FORMAT_VERSION,
        **_limits(data, "", fail),
        provenance=tuple(provenance.items()),
    )


def _device_from_dict(
    item: Any, index: int, fail: Callable[[str], RecordedFormatError]
) -> DeviceSpec:
    at = f"devices[{index}]"
    if not isinstance(item, dict):
        raise fail(f"{at} must be a table, got {item!r}")
    if isinstance(item.get("name"), str) and item["name"]:
        at = f"{at} ({item['name']})"
    _check_keys(item, _DEVICE_KEYS, _DEVICE_REQUIRED, f"{at}: ", fail)

    name = _text(item["name"], f"{at}.name", fail)
    if any(ch in name for ch in "./\\") or name in ("labels", "dataset"):
        raise fail(f"{at}.name {name!r} must not contain '.', '/' or '\\' nor be a reserved name")
    side = item["side"]
    if side not in SIDES:
        raise fail(f"{at}.side {side!r} must be one of {', '.join(SIDES)}")
    rate = item["rate_hz"]
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0 < rate < math.inf:
        raise fail(f"{at}.rate_hz must be a positive number, got {rate!r}")
    time_column = _text(item.get("time_column", "time"), f"{at}.time_column", fail)
    sync_columns = _texts(item.get("sync_columns", []), f"{at}.sync_columns", fail, nonempty=False)

    modalities_data = item["modalities"]
    if not isinstance(modalities_data, dict) or not modalities_data:
        raise fail(f"{at}.modalities must be a non-empty table (modality -> columns)")
    modalities: dict[str, tuple[str, ...]] = {}
    owner: dict[str, str] = {}
    for modality, columns in modalities_data.items():
        if not modality:
            raise fail(f"{at}.modalities: modality names must not be empty")
        cols = _texts(columns, f"{at}.modalities.{modality}", fail, nonempty=True)
        for column in cols:
            if column in owner:
                raise fail(
                    f"{at}.modalities.{modality}: column {column!r} already belongs to "
                    f"modality {owner[column]!r}"
                )
            owner[column] = modality
        modalities[modality] = cols
    for column in (*owner, *sync_columns):
        if column == time_column:
            raise fail(f"{at}: the time column {time_column!r} cannot also be a data column")
    return DeviceSpec(
        name=name,
        side=side,
        rate_hz=float(rate),
        modalities=modalities,
        time_column=time_column,
        sync_columns=sync_columns,
        **_limits(item, f"{at}.", fail),
    )


def _limits(
    table: Mapping[str, Any], prefix: str, fail: Callable[[str], RecordedFormatError]
) -> dict[str, float]:
    """The timing limits a table sets (rate_tolerance, max_gap_s), checked."""
    limits = {}
    for key in _LIMIT_KEYS:
        if key in table:
            problem = limit_problem(f"{prefix}{key}", key, table[key])
            if problem:
                raise fail(problem)
            limits[key] = float(table[key])
    return limits


def _check_keys(
    table: Mapping[str, Any],
    allowed: Sequence[str],
    required: Sequence[str],
    at: str,
    fail: Callable[[str], RecordedFormatError],
) -> None:
    for key in table:
        if key not in allowed:
            raise fail(f"{at}unknown key {key!r} (expected some of {', '.join(allowed)})")
    for key in required:
        if key not in table:
            raise fail(f"{at}missing key {key!r}")


def _text(value: Any, field: str, fail: Callable[[str], RecordedFormatError]) -> str:
    if not isinstance(value, str) or not value:
        raise fail(f"{field} must be a non-empty string, got {value!r}")
    return value


def _texts(
    value: Any, field: str, fail: Callable[[str], RecordedFormatError], *, nonempty: bool
) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise fail(f"{field} must be a list of non-empty strings, got {value!r}")
    if nonempty and not value:
        raise fail(f"{field} must not be empty")
    for i, v in enumerate(value):
        if v in value[:i]:
            raise fail(f"{field}: {v!r} appears twice")
    return tuple(value)


# --------------------------------------------------------------------------------------------
# Sessions and files


def discover_sessions(root: PathLike, manifest: Manifest) -> list[tuple[str, str]]:
    """``(participant, session)`` of every ``<p>/<s>/`` folder holding a labels file, sorted,
    without the manifest's ``exclude``; hidden folders are skipped."""
    base = Path(root)
    if not base.is_dir():
        raise _fail(str(root), "dataset folder not found")
    found = []
    for participant in sorted(p for p in base.iterdir() if p.is_dir()):
        if participant.name.startswith("."):
            continue
        for session in sorted(s for s in participant.iterdir() if s.is_dir()):
            if session.name.startswith("."):
                continue
            if any((session / name).is_file() for name in LABEL_FILES):
                found.append((participant.name, session.name))
    excluded = set(manifest.exclude)
    unknown = [item for item in manifest.exclude if tuple(item.split("/")) not in found]
    if unknown:
        raise _fail(
            MANIFEST_FILE,
            f"exclude entry {unknown[0]!r} names no session (no "
            f"folder {unknown[0]}/ with a labels file)",
        )
    return [(p, s) for p, s in found if f"{p}/{s}" not in excluded]


def read_raw_session(
    root: PathLike, manifest: Manifest, participant: str, session: str
) -> RawSession:
    """Read one session as stored: every device file and the labels, validated."""
    key = f"{participant}/{session}"
    folder = Path(root) / participant / session
    if not folder.is_dir():
        raise _fail(key, "no such session folder")
    recordings = {}
    for device in manifest.devices:
        path, where = folder / f"{device.name}.csv", f"{key}/{device.name}.csv"
        recordings[device.name] = _read_device_csv(path, where, device)
    items = _read_labels(folder, key)
    labels = _check_labels(items, manifest)
    if manifest.sync_method == "none":
        spans = [(r.time[0], r.time[-1], d.rate_hz) for d, r in _pairs(manifest, recordings)]
        check_inside(items, *common_span(spans))
    return RawSession(participant, session, recordings, labels)


def _pairs(
    manifest: Manifest, recordings: Mapping[str, DeviceRecording]
) -> list[tuple[DeviceSpec, DeviceRecording]]:
    return [(d, recordings[d.name]) for d in manifest.devices]


def _read_text(path: Path, where: str) -> str:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _fail(where, "file not found") from None
    except OSError as error:
        raise _fail(where, f"cannot read the file ({error.strerror or error})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise _fail(f"{where}:{line}", "not UTF-8 text") from None


def _split_lines(text: str) -> list[str]:
    if "\r" in text:
        text = text.replace("\r\n", "\n")
    lines = text.split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    return lines


def _read_device_csv(path: Path, where: str, device: DeviceSpec) -> DeviceRecording:
    if not path.is_file():
        raise _fail(where, f"missing device file (device {device.name!r} is in dataset.toml)")
    text = _read_text(path, where)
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
            number = _parse_number(cell)
            if number is None:
                raise _fail(at, f"column {names[j]!r}: {cell!r} is not a number")
            if not math.isfinite(number):
                raise _fail(at, f"column {names[j]!r}: {cell.strip()!r} is not a finite number")
            values[row, j] = number
    return values


def _parse_number(cell: str) -> float | None:
    text = cell.strip()
    # float() also takes '1_000' and non-ASCII digits, which are not CSV decimal numbers.
    if not text or not text.isascii() or "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


# --------------------------------------------------------------------------------------------
# Labels

_Item = tuple[Segment, str]  # a segment and where it came from ("file:line" or "file: task ...")


def _labels_file(folder: Path, key: str) -> tuple[Path, str]:
    present = [name for name in LABEL_FILES if (folder / name).is_file()]
    if not present:
        raise _fail(key, f"no labels file ({' or '.join(LABEL_FILES)})")
    if len(present) > 1:
        raise _fail(f"{key}/{present[1]}", f"both {' and '.join(present)} exist; keep one")
    return folder / present[0], f"{key}/{present[0]}"


def _read_labels(folder: Path, key: str) -> list[_Item]:
    path, where = _labels_file(folder, key)
    text = _read_text(path, where)
    if path.suffix == ".csv":
        return _labels_from_csv(text, where)
    return _labels_from_json(text, where)


def _labels_from_csv(text: str, where: str) -> list[_Item]:
    items: list[_Item] = []
    reader = csv.reader(text.splitlines(), strict=True)
    try:
        header = next(reader, None)
        if header is None or tuple(h.strip() for h in header) != LABELS_HEADER:
            raise _fail(f"{where}:1", f"header must be {','.join(LABELS_HEADER)}, got {header!r}")
        for row in reader:
            at = f"{where}:{reader.line_num}"
            if not any(cell.strip() for cell in row):
                continue
            if len(row) != 3:
                raise _fail(at, f"expected 3 fields (start,end,label), found {len(row)}")
            start, end = (_label_time(row[i], LABELS_HEADER[i], at) for i in (0, 1))
            items.append((Segment(start, end, row[2]), at))
    except csv.Error as error:
        raise _fail(f"{where}:{reader.line_num}", f"malformed CSV ({error})") from None
    return items


def _label_time(cell: str, column: str, at: str) -> float:
    number = _parse_number(cell)
    if number is None:
        raise _fail(at, f"column {column!r}: {cell!r} is not a number")
    if not math.isfinite(number):
        raise _fail(at, f"column {column!r}: {cell.strip()!r} is not a finite number")
    return number


def _labels_from_json(text: str, where: str) -> list[_Item]:
    """Segments of a Label Studio export: a list of tasks (or one task), each with
    ``annotations`` (or legacy ``completions``) whose ``result`` items are time-series labels."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise _fail(f"{where}:{error.lineno}:{error.colno}", f"invalid JSON: {error.msg}") from None
    tasks = data if isinstance(data, list) else [data]
    items: list[_Item] = []
    for t, task in enumerate(tasks):
        at = f"{where}: task {t}"
        if not isinstance(task, dict):
            raise _fail(at, "expected an object")
        annotations = task.get("annotations", task.get("completions"))
        if not isinstance(annotations, list):
            raise _fail(at, "expected a list under 'annotations' (or 'completions')")
        kept = [a for a in annotations if not (isinstance(a, dict) and a.get("was_cancelled"))]
        if len(kept) > 1:
            raise _fail(at, f"{len(kept)} annotations; export one annotation per task")
        for annotation in kept:
            if not isinstance(annotation, dict) or not isinstance(annotation.get("result"), list):
                raise _fail(at, "an annotation needs a 'result' list")
            for r, result in enumerate(annotation["result"]):
                items.extend(_label_studio_result(result, f"{at}, result {r}"))
    return items


def _label_studio_result(result: Any, at: str) -> list[_Item]:
    if not isinstance(result, dict):
        raise _fail(at, "expected an object")
    if result.get("type", "timeserieslabels") != "timeserieslabels":
        return []  # other controls of the labelling config (choices, relations, ...)
    value = result.get("value")
    if not isinstance(value, dict):
        raise _fail(at, "missing 'value' object")
    times = []
    for key in ("start", "end"):
        if key not in value:
            raise _fail(at, f"value has no {key!r}")
        x = value[key]
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise _fail(at, f"value {key!r} must be a finite number of seconds, got {x!r}")
        times.append(float(x))
    names = value.get("timeserieslabels")
    if not isinstance(names, list) or len(names) != 1 or not isinstance(names[0], str):
        raise _fail(at, f"'timeserieslabels' must be a one-element list of text, got {names!r}")
    return [(Segment(times[0], times[1], names[0]), at)]


def _check_labels(items: list[_Item], manifest: Manifest) -> tuple[Segment, ...]:
    """Vocabulary, end > start and no overlap; the segments sorted by start."""
    vocabulary = set(manifest.labels)
    for segment, at in items:
        if segment.label not in vocabulary:
            raise _fail(at, f"label {segment.label!r} is not in the vocabulary")
        if not segment.end > segment.start:
            raise _fail(at, f"end {_num(segment.end)} is not after start {_num(segment.start)}")
    ordered = sorted(items, key=lambda item: (item[0].start, item[0].end))
    for (a, at_a), (b, at_b) in itertools.pairwise(ordered):
        if b.start < a.end:
            raise _fail(
                at_b,
                f"segment {b.label!r} {_num(b.start)}–{_num(b.end)} s overlaps {a.label!r} "
                f"{_num(a.start)}–{_num(a.end)} s ({at_a})",
            )
    return tuple(segment for segment, _ in ordered)


# --------------------------------------------------------------------------------------------
# Whole sessions and datasets


def read_session(
    root: PathLike,
    manifest: Manifest,
    participant: str,
    session: str,
    max_gap_s: float | None = None,
    *,
    rate_tolerance: float | None = None,
) -> Session:
    """Read one session and synchronise it; ``max_gap_s`` and ``rate_tolerance`` override the
    manifest's timing limits (None: the manifest's)."""
    raw = read_raw_session(root, manifest, participant, session)
    _, labels_where = _labels_file(Path(root) / participant / session, raw.key)
    return synchronise(
        raw, manifest, max_gap_s, rate_tolerance=rate_tolerance, labels_file=labels_where
    )


def read_dataset(
    root: PathLike,
    max_gap_s: float | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    *,
    rate_tolerance: float | None = None,
    skip_bad_sessions: bool = False,
    sessions: Sequence[str] | None = None,
) -> Dataset:
    """Read the manifest and every discovered session (or only ``sessions``, keys such as
    ``P01/S1``, in dataset order); ``progress(done, total, key)`` after each.

    ``max_gap_s`` and ``rate_tolerance`` override the manifest's timing limits. With
    ``skip_bad_sessions`` a session the reader rejects is left out and its error message kept in
    ``Dataset.skipped``; when that leaves none, the dataset is rejected."""
    manifest = read_manifest(root)
    keys = discover_sessions(root, manifest)
    if sessions is not None:
        unknown = sorted(set(sessions) - {f"{p}/{s}" for p, s in keys})
        if unknown:
            raise _fail(str(root), f"no session(s) {', '.join(unknown)} in the dataset")
        keys = [(p, s) for p, s in keys if f"{p}/{s}" in sessions]
    read, skipped = [], []
    for done, (participant, session) in enumerate(keys, start=1):
        try:
            read.append(
                read_session(
                    root, manifest, participant, session, max_gap_s, rate_tolerance=rate_tolerance
                )
            )
        except RecordedFormatError as error:
            if not skip_bad_sessions:
                raise
            skipped.append(str(error))
        if progress is not None:
            progress(done, len(keys), f"{participant}/{session}")
    if keys and not read:
        raise _fail(
            str(root),
            f"every session ({len(keys)}) was rejected and skipped; the first: {skipped[0]}",
        )
    return Dataset(manifest=manifest, sessions=tuple(read), root=str(root), skipped=tuple(skipped))
