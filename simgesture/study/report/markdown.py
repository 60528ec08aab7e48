"""Markdown tables and the text of their cells."""

from __future__ import annotations

import math

import numpy as np


def table(header: list[str], lines: list[list[str]]) -> str:
    """A Markdown table: the header, its rule, one line per row."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(out)


def number(value: float, digits: int = 1) -> str:
    """``value`` to ``digits`` decimals, or ``–`` where it is not finite."""
    return f"{value:.{digits}f}" if math.isfinite(value) else "–"


def quartiles(values: list[float]) -> str:
    """``median [Q1, Q3] (n=N)``, or ``– (n=0)``."""
    if not values:
        return "– (n=0)"
    q1, median, q3 = np.percentile(values, [25, 50, 75])
    return f"{median:.1f} [{q1:.1f}, {q3:.1f}] (n={len(values)})"


def rate_cell(per_hour: float, hours: float) -> str:
    """``rate (h of Null)``."""
    return f"{number(per_hour, 1)} ({hours:.2f} h)"


def latency_cell(latencies: list[float]) -> str:
    """``median / p95 (n)`` of gesture latencies, s."""
    if not latencies:
        return "– (n=0)"
    median, p95 = np.percentile(latencies, [50, 95])
    return f"{median:.2f} / {p95:.2f} (n={len(latencies)})"
