"""The labels of a recorded session, ``labels.csv`` or a Label Studio export ``labels.json``:
reading the segments and checking them against the vocabulary (docs/recorded-format.md,
"Labels")."""

from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path
from typing import Any

from simgesture.streams.errors import fail as _fail
from simgesture.streams.errors import number_text as _num
from simgesture.streams.text_files import parse_number, read_text
from simgesture.streams.types import Manifest, Segment

LABEL_FILES = ("labels.csv", "labels.json")
LABELS_HEADER = ("start", "end", "label")

# A segment and where it came from ("file:line" or "file: task ...").
LabelItem = tuple[Segment, str]


def labels_file(folder: Path, key: str) -> tuple[Path, str]:
    """The session's one labels file and its name in errors (``key`` is ``participant/session``)."""
    present = [name for name in LABEL_FILES if (folder / name).is_file()]
    if not present:
        raise _fail(key, f"no labels file ({' or '.join(LABEL_FILES)})")
    if len(present) > 1:
        raise _fail(f"{key}/{present[1]}", f"both {' and '.join(present)} exist; keep one")
    return folder / present[0], f"{key}/{present[0]}"


def read_labels(folder: Path, key: str) -> list[LabelItem]:
    """The segments of the session's labels file, each with where it came from, unchecked."""
    path, where = labels_file(folder, key)
    text = read_text(path, where)
    if path.suffix == ".csv":
        return _labels_from_csv(text, where)
    return _labels_from_json(text, where)


def _labels_from_csv(text: str, where: str) -> list[LabelItem]:
    items: list[LabelItem] = []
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
    number = parse_number(cell)
    if number is None:
        raise _fail(at, f"column {column!r}: {cell!r} is not a number")
    if not math.isfinite(number):
        raise _fail(at, f"column {column!r}: {cell.strip()!r} is not a finite number")
    return number


def _labels_from_json(text: str, where: str) -> list[LabelItem]:
    """Segments of a Label Studio export: a list of tasks (or one task), each with
    ``annotations`` (or legacy ``completions``) whose ``result`` items are time-series labels."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise _fail(f"{where}:{error.lineno}:{error.colno}", f"invalid JSON: {error.msg}") from None
    tasks = data if isinstance(data, list) else [data]
    items: list[LabelItem] = []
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


def _label_studio_result(result: Any, at: str) -> list[LabelItem]:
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


def check_labels(items: list[LabelItem], manifest: Manifest) -> tuple[Segment, ...]:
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
