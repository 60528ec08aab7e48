"""Per-run figures pooled over a group of runs (those that did not break): recall, time to
complete, command accuracy, latencies, false activations, Levenshtein accuracy."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from simgesture.study.report.markdown import number
from simgesture.study.report.rows import Row, finite, unbroken


@dataclass(frozen=True)
class Measured:
    """A per-run figure over the runs that did not break: mean ± standard error over the runs
    that have it, and how many do not (shown, never dropped silently)."""

    mean: float
    error: float
    runs: int  # that have the figure
    without: int  # that have none (NaN)

    def __str__(self) -> str:
        text = f"{number(self.mean, 3)} ± {number(self.error, 3)} (n={self.runs}"
        return text + (f"; {self.without} without" if self.without else "") + ")"


def measured(rows: Iterable[Row], term: str) -> Measured:
    """``term`` (a per-run score term) over the runs that did not break."""
    values = [r.get(term) for r in unbroken(rows)]
    numbers = finite(values)
    if not numbers:
        return Measured(math.nan, math.nan, 0, len(values))
    error = float(np.std(numbers, ddof=1) / math.sqrt(len(numbers))) if len(numbers) > 1 else 0.0
    return Measured(float(np.mean(numbers)), error, len(numbers), len(values) - len(numbers))


def completion_times(rows: Iterable[Row]) -> list[float]:
    """Times to complete of the successful runs that have one."""
    return finite(r.get("time_to_complete_s") for r in unbroken(rows) if r.get("success") is True)


def command_accuracy(rows: Iterable[Row]) -> tuple[float, int, int]:
    """The share of every accepted command that was intended, pooled over the runs that did
    not break: (share, commands, runs that accepted none). A run with no accepted command
    adds no command and is counted as such; NaN without any command."""
    rows = unbroken(rows)
    commands = sum(int(r.get("commands_accepted") or 0) for r in rows)
    unintended = sum(int(r.get("unintended_commands") or 0) for r in rows)
    silent = sum(1 for r in rows if not r.get("commands_accepted"))
    return (1.0 - unintended / commands if commands else math.nan, commands, silent)


def pooled_latencies(rows: Iterable[Row]) -> list[float]:
    """Every decided gesture's latency from its end, over the runs that did not break."""
    return [float(v) for r in unbroken(rows) for v in (r.get("latencies_from_end_s") or ())]


def false_activations_per_null_hour(rows: Iterable[Row]) -> tuple[float, float]:
    """(false activations per hour of Null time, hours of Null time), pooled over the runs
    that did not break; NaN without Null time."""
    rows = unbroken(rows)
    hours = sum(float(r.get("null_time_s") or 0.0) for r in rows) / 3600.0
    count = sum(int(r.get("false_activations") or 0) for r in rows)
    return (count / hours if hours > 0 else math.nan, hours)


def levenshtein_accuracy(rows: Iterable[Row]) -> float:
    """1 - the summed edit distances / the summed performed gestures of the runs that did not
    break (the pooled continuous-recognition accuracy); NaN when none was performed."""
    rows = unbroken(rows)
    performed = sum(int(r.get("gestures_performed") or 0) for r in rows)
    distance = sum(int(r.get("command_edit_distance") or 0) for r in rows)
    return 1.0 - distance / performed if performed else math.nan
