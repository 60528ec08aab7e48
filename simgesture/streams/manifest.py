"""The manifest of a recorded dataset, ``dataset.toml``: reading it and checking every key
(docs/recorded-format.md, "The manifest")."""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from simgesture.streams.errors import RecordedFormatError
from simgesture.streams.errors import fail as _fail
from simgesture.streams.synchronise import limit_problem
from simgesture.streams.text_files import PathLike, read_text
from simgesture.streams.types import FORMAT_VERSION, SIDES, SYNC_METHODS, DeviceSpec, Manifest

MANIFEST_FILE = "dataset.toml"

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
    text = read_text(Path(root) / MANIFEST_FILE, MANIFEST_FILE)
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
