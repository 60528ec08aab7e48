"""A study's rows as the report reads them: grouped, and reduced to their numbers."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

import numpy as np

Row = dict[str, Any]


def unbroken(rows: Iterable[Row]) -> list[Row]:
    """The runs that did not break with an error (a run that broke is not a mission)."""
    return [r for r in rows if not r.get("error")]


def group_by(rows: list[Row], *keys: str) -> dict[tuple, list[Row]]:
    """The rows of each combination of the values of ``keys``, in the rows' order."""
    groups: dict[tuple, list[Row]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in keys)].append(row)
    return groups


def finite(values: Iterable[Any]) -> list[float]:
    """The finite numbers among ``values`` (no bools, no None, no NaN)."""
    return [
        float(v)
        for v in values
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ]


def mean(values: Iterable[Any]) -> float:
    """The mean of the finite numbers among ``values``; NaN without any."""
    numbers = finite(values)
    return float(np.mean(numbers)) if numbers else math.nan
