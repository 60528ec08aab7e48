"""Appending to a run's log (``EventLog``) and the sinks its records go to.

Every record is made of plain JSON values when it is appended (``plain``), so the log held in
memory and the same log read back from its file are equal, and whatever is computed from one
is computed from the other: a stored run re-scores byte for byte. A sink may also take
*extras* beside a record: values that are not logged because they can be made again from the
log (the sensor samples a seed re-synthesises, a camera frame the logged pose renders), which
the recording uses while the run flies.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np
import orjson

from simgesture.runlog.schema import HEADER, LOG_NAME, PARTIAL_NAME, SCHEMA_VERSION

FLUSH_EVERY_S = 1.0  # simulated seconds between flushes of the file: a cut leaves this much


def plain(value: Any) -> Any:
    """``value`` as JSON has it: arrays and tuples as lists, numpy scalars as Python numbers,
    a NaN or infinity as None (strict JSON has neither)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, bool | int | str) or value is None:
        return value
    if isinstance(value, float):  # numpy's float64 too: a subclass, made a float
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return plain(float(value))
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        # the common case, a row of finite floats (an array's ``tolist``), in one pass
        if all(type(v) is float for v in value) and math.isfinite(sum(value)):
            return list(value)
        return [plain(v) for v in value]
    raise TypeError(f"a run log holds JSON values only, not {type(value).__name__}: {value!r}")


def line(record: Mapping[str, Any]) -> bytes:
    """One record as its line of the file: compact, strict JSON (orjson writes the shortest
    digits that read back as the same float, as Python's ``repr`` does, seven times faster
    than ``json``: the file costs a mission a few per cent of its time, not ten)."""
    return orjson.dumps(record) + b"\n"


class Sink(Protocol):
    """Where a log's records go as they are appended."""

    def write(self, record: dict[str, Any], extras: Mapping[str, Any]) -> None: ...

    def close(self, complete: bool) -> None:
        """The run ended (``complete``) or was cut short."""
        ...


class FileSink:
    """The log as JSON Lines in ``folder``: ``events.partial.jsonl`` while the run goes,
    flushed every ``FLUSH_EVERY_S`` of simulated time, renamed ``events.jsonl`` once it ended;
    a run cut short leaves the partial file, readable up to its last whole line."""

    def __init__(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.partial, self.path = folder / PARTIAL_NAME, folder / LOG_NAME
        self.path.unlink(missing_ok=True)  # an earlier run's log is not this run's
        self._file: IO[bytes] | None = self.partial.open("wb")
        self._next_flush = 0.0

    def write(self, record: dict[str, Any], extras: Mapping[str, Any]) -> None:
        assert self._file is not None, "the run log was closed"
        self._file.write(line(record))
        t = record.get("t")
        if record["kind"] == HEADER or (t is not None and t >= self._next_flush):
            self._file.flush()
            if t is not None:
                self._next_flush = math.floor(t / FLUSH_EVERY_S + 1e-9) * FLUSH_EVERY_S + 1.0

    def close(self, complete: bool) -> None:
        if self._file is None:
            return
        self._file.close()
        self._file = None
        if complete:
            os.replace(self.partial, self.path)


class EventLog:
    """One run's log: its header, then records appended in the order they happened, held in
    memory (``records``) and passed to every sink."""

    def __init__(self, header: Mapping[str, Any], sinks: list[Sink] | None = None) -> None:
        self.records: list[dict[str, Any]] = []
        self.sinks: list[Sink] = list(sinks or [])
        self.append(HEADER, None, schema=SCHEMA_VERSION, **header)

    @property
    def header(self) -> dict[str, Any]:
        return self.records[0]

    def append(
        self,
        kind: str,
        t: float | None,
        extras: Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> dict[str, Any]:
        """Append one record of ``kind`` at simulated time ``t`` (None: timeless) and return
        it; ``extras`` go to the sinks beside it, unlogged."""
        return self.append_plain(kind, t, plain(fields), extras)

    def append_plain(
        self,
        kind: str,
        t: float | None,
        fields: dict[str, Any],
        extras: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """``append`` for ``fields`` that are plain JSON values already (``plain`` would give
        them back unchanged): the 100 Hz vehicle batches, checked in bulk by their maker."""
        record = {"kind": kind, **({} if t is None else {"t": plain(t)}), **fields}
        self.records.append(record)
        for sink in self.sinks:
            sink.write(record, extras or {})
        return record

    def add_sink(self, sink: Sink) -> None:
        """A sink that also receives every record appended so far (the header first)."""
        for record in self.records:
            sink.write(record, {})
        self.sinks.append(sink)

    def close(self, complete: bool = True) -> None:
        for sink in self.sinks:
            sink.close(complete)
