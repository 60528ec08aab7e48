"""``results.csv``: one row per run, appended as runs finish, so an interrupted study resumes
where it stopped; sorted by (scenario, condition, seed) once the study completes."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from simgesture.atomic import write_csv
from simgesture.study.plan import RunKey

KEY_COLUMNS = ("scenario", "condition", "seed")
TEXT_COLUMNS = (
    "scenario",
    "condition",
    "rule",
    "pending_goal",
    "failure_reason",
    "error",
    "recording",
)
# Columns of numbers, each cell the run's values separated by spaces
LIST_COLUMNS = ("latencies_from_end_s",)


class ResultsError(ValueError):
    pass


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, tuple | list):
        return " ".join(_cell(float(v)) for v in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_cell(column: str, text: str) -> Any:
    """A results cell back as a value: bools, ints, floats, text; empty is None."""
    if text == "":
        return None
    if column in TEXT_COLUMNS:
        return text
    if column in LIST_COLUMNS:
        try:
            return tuple(float(v) for v in text.split())
        except ValueError:
            raise ResultsError(f"column {column}: {text!r} is not numbers") from None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            return text


def _cut_to_last_line(path: Path) -> None:
    """Drop a last row that an interruption cut short, so that the next row starts a line of
    its own (that run is simply done again)."""
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        with path.open("r+b") as handle:
            handle.truncate(data.rfind(b"\n") + 1)


class ResultsTable:
    """The rows so far of ``path`` (read when it exists), and appending new ones."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.path = path
        self.rows: dict[RunKey, dict[str, Any]] = {}
        self.columns = list(columns)
        if path.exists() and path.stat().st_size > 0:
            self._check_header()  # before anything is changed: a foreign file stays as it is
            _cut_to_last_line(path)
            self._read()
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            with path.open("w", newline="") as handle:
                csv.writer(handle, lineterminator="\n").writerow(self.columns)

    def _check_header(self) -> None:
        with self.path.open("rb") as handle:
            first = handle.readline()
        try:
            header = next(csv.reader([first.decode("utf-8")]), [])
        except UnicodeDecodeError:
            raise ResultsError(
                f"{self.path}: not a results table (not UTF-8 text); it was left as it is: "
                "use another --out"
            ) from None
        if header != self.columns:
            raise ResultsError(
                f"{self.path}: its columns are not this study's (results of another "
                "version, or another file?); it was left as it is: use another --out"
            )

    def _read(self) -> None:
        try:
            with self.path.open(newline="", encoding="utf-8") as handle:
                self._parse(csv.DictReader(handle))
        except UnicodeDecodeError as error:
            raise ResultsError(
                f"{self.path}: not UTF-8 text after its header (byte {error.start}): a "
                "damaged results file; use another --out"
            ) from None

    def _parse(self, reader: csv.DictReader) -> None:
        for line, raw in enumerate(reader, start=2):
            if None in raw or any(v is None for v in raw.values()):
                raise ResultsError(
                    f"{self.path}:{line}: a row with "
                    f"{len([v for v in raw.values() if v is not None])} "
                    f"cells, expected {len(self.columns)}"
                )
            row = {c: parse_cell(c, raw[c]) for c in self.columns}
            try:
                key = RunKey(row["scenario"], row["condition"], int(row["seed"]))
            except (TypeError, ValueError):
                raise ResultsError(f"{self.path}:{line}: bad seed {raw['seed']!r}") from None
            self.rows[key] = row

    def __contains__(self, key: RunKey) -> bool:
        return key in self.rows

    def append(self, row: dict[str, Any]) -> None:
        key = RunKey(row["scenario"], row["condition"], int(row["seed"]))
        unknown = [c for c in row if c not in self.columns]
        if unknown:
            raise ResultsError(
                f"{self.path}: run {key} has columns the file lacks: "
                f"{', '.join(unknown)} (results from another version?)"
            )
        cells = [_cell(row.get(c)) for c in self.columns]
        with self.path.open("a", newline="") as handle:
            csv.writer(handle, lineterminator="\n").writerow(cells)
        # kept as it reads back (NaN as None, floats as written): resumed or not, the same
        self.rows[key] = {c: parse_cell(c, v) for c, v in zip(self.columns, cells, strict=True)}

    def finish(self) -> None:
        """Rewrite the file sorted by run key (atomically), so the same study gives the same
        file whatever order its runs finished in."""
        write_csv(
            self.path,
            [self.columns]
            + [[_cell(self.rows[key].get(c)) for c in self.columns] for key in sorted(self.rows)],
        )
