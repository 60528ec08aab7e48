"""Mission success rates with their Wilson 95 % intervals."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from simgesture.study.report.rows import Row, unbroken


def wilson_interval(successes: int, runs: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion."""
    if runs == 0:
        return (math.nan, math.nan)
    p = successes / runs
    centre = (p + z * z / (2 * runs)) / (1 + z * z / runs)
    half = z * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / (1 + z * z / runs)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class Rate:
    """``successes`` of ``runs``, shown as a percentage with its interval and n."""

    successes: int
    runs: int

    @property
    def value(self) -> float:
        return self.successes / self.runs if self.runs else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.runs)

    def __str__(self) -> str:
        low, high = self.interval
        return f"{100 * self.value:.0f} % [{100 * low:.0f}, {100 * high:.0f}] (n={self.runs})"


def success_rate(rows: Iterable[Row]) -> Rate:
    """Missions that succeeded of those that ran (a run that broke is not a mission)."""
    rows = unbroken(rows)
    return Rate(sum(1 for r in rows if r.get("success") is True), len(rows))
