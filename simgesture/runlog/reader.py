"""Reading a stored run log back (``read_log``), whole or as the prefix a cut run left."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from simgesture.runlog.schema import (
    END,
    HEADER,
    LOG_NAME,
    PARTIAL_NAME,
    READABLE_VERSIONS,
    SCHEMA_VERSION,
)


class RunLogError(ValueError):
    """A run folder or log this code cannot read; the message names the file and why."""


@dataclass(frozen=True)
class RunLog:
    """A run's records as read from its file (or held by the loop that made them)."""

    records: tuple[dict[str, Any], ...]
    complete: bool  # the run ended and renamed its log; False: the prefix a cut run left
    path: Path | None = None

    @property
    def header(self) -> dict[str, Any]:
        return self.records[0]

    def of(self, *kinds: str) -> list[dict[str, Any]]:
        """The records of ``kinds``, in order."""
        return [r for r in self.records if r["kind"] in kinds]

    def last(self, kind: str) -> dict[str, Any] | None:
        return next((r for r in reversed(self.records) if r["kind"] == kind), None)

    @property
    def ended(self) -> bool:
        return self.last(END) is not None


def log_path(run: Path) -> Path:
    """The log in run folder ``run`` (or ``run`` itself, a log file): the finished one, else
    the partial one a cut run left."""
    if run.is_file():
        return run
    for name in (LOG_NAME, PARTIAL_NAME):
        if (run / name).is_file():
            return run / name
    if not run.is_dir():
        raise RunLogError(f"{run}: no such run folder or log")
    raise RunLogError(
        f"{run}: no run log ({LOG_NAME}): a run made before the run log existed (schema "
        f"{SCHEMA_VERSION}) cannot be re-scored; fly it again"
    )


def digest(path: Path) -> str:
    """sha256 of a log file's bytes: what a study row says it was scored from."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_log(run: Path) -> RunLog:
    """The log of run folder (or log file) ``run``. A last line cut short (the run was
    stopped mid-write) is left out; any other line that is not a JSON record, a missing
    header, or a schema this code cannot read is an error naming the file and line."""
    path = log_path(run)
    text = path.read_text(encoding="utf-8")
    # what follows the last newline is "" in a whole file, or the line being written when the
    # run was stopped: dropped either way
    lines = text.split("\n")[:-1]
    records = []
    for number, content in enumerate(lines, start=1):
        try:
            record = json.loads(content)
        except json.JSONDecodeError as error:
            raise RunLogError(f"{path}:{number}: not a JSON record ({error.msg})") from None
        if not isinstance(record, dict) or not isinstance(record.get("kind"), str):
            raise RunLogError(f"{path}:{number}: a record must be an object with a 'kind'")
        records.append(record)
    if not records or records[0]["kind"] != HEADER:
        raise RunLogError(f"{path}:1: a run log starts with its header record")
    version = records[0].get("schema")
    if version not in READABLE_VERSIONS:
        raise RunLogError(
            f"{path}:1: run log schema {version!r}; this code reads schema "
            f"{', '.join(map(str, READABLE_VERSIONS))}: use the simgesture that wrote it"
        )
    return RunLog(tuple(records), complete=path.name == LOG_NAME, path=path)
