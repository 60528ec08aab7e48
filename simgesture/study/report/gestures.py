"""The report's section on what became of the operator's gestures in the loop: recall,
misses and misreadings, false activations, latency and Levenshtein accuracy."""

from __future__ import annotations

from simgesture.study.report.markdown import latency_cell, number, rate_cell, table
from simgesture.study.report.measures import (
    false_activations_per_null_hour,
    levenshtein_accuracy,
    measured,
    pooled_latencies,
)
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, mean, unbroken

HEADER = [
    "condition",
    "success",
    "recall",
    "missed / run",
    "read as other / run",
    "misreadings / run",
    "performed / run",
    "FA / Null hour (Null h)",
    "latency from end, median / p95 (s)",
    "Levenshtein accuracy",
]


def _gesture_line(condition: str, mine: list[Row]) -> list[str]:
    """One condition's cells, from its runs that did not break."""
    return [
        condition,
        str(success_rate(mine)),
        str(measured(mine, "recall")),
        number(mean(r.get("gestures_missed") for r in mine)),
        number(mean(r.get("gestures_accepted_other") for r in mine)),
        number(mean(r.get("misreadings") for r in mine)),
        number(mean(r.get("gestures_performed") for r in mine)),
        rate_cell(*false_activations_per_null_hour(mine)),
        latency_cell(pooled_latencies(mine)),
        number(levenshtein_accuracy(mine), 3),
    ]


def gesture_section(rows: list[Row], conditions: list[str]) -> list[str]:
    """Per condition: what became of the operator's gestures, beside mission success."""
    lines = [_gesture_line(c, unbroken(r for r in rows if r["condition"] == c)) for c in conditions]
    return [
        "### The operator's gestures in the loop",
        "",
        "A decision, and an accepted command, is credited to the gesture being performed or "
        "that ended at most 2 s before (one rule, the offline replay's too). Recall: the share "
        "of the operator's deliberate gestures decided as intended (mean ± SE over every run; a"
        " run that recognised nothing counts 0). Missed: gestures with no decision. Read as "
        "other: gestures decided as another command at least once (even when the right one "
        "followed); misreadings: every such decision. False activations: decisions credited to "
        "no gesture, per hour of Null time (the hops at which a decision was possible, outside "
        "every gesture and its 2 s credit), pooled over the runs, the hours of Null in "
        "brackets. Latency: from a gesture's end to its first intended decision, median / 95th "
        "percentile over every decided gesture of the condition (negative when decided before "
        "the operator finished). Levenshtein accuracy: 1 − (substitutions + insertions + "
        "deletions) / performed, the decided command sequence against the performed one, pooled"
        " over runs. Means per run.",
        "",
        table(HEADER, lines),
        "",
    ]
