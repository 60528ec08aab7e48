"""Safety events: which terms count, their totals, and the report's section on them per
condition and per scenario."""

from __future__ import annotations

from collections.abc import Iterable

from simgesture.study.report.conditions import is_swap, nominal_accuracy
from simgesture.study.report.markdown import number, table
from simgesture.study.report.rows import Row, group_by, unbroken

# The order of the criticality and fault tables' columns
SAFETY_TERMS = (
    "airborne_disarm_attempts",
    "unintended_brake_releases",
    "geofence_breaches",
    "collisions",
)
# The safety section's columns, in its order
SAFETY_NAMES = {
    "airborne_disarm_attempts": "airborne disarm attempts",
    "unintended_brake_releases": "unintended brake releases",
    "collisions": "collisions",
    "geofence_breaches": "geofence breaches",
}


def safety_counts(rows: Iterable[Row]) -> tuple[dict[str, int], int]:
    """Each safety term's total over the runs that did not break, and how many runs."""
    rows = unbroken(rows)
    return {t: sum(int(r.get(t) or 0) for r in rows) for t in SAFETY_NAMES}, len(rows)


def _safety_cells(rows: Iterable[Row]) -> list[str]:
    """The runs, then each term's total and, in brackets, per run."""
    totals, runs = safety_counts(rows)
    return [
        str(runs),
        *[f"{totals[t]} ({number(totals[t] / runs, 2) if runs else '–'})" for t in SAFETY_NAMES],
    ]


def safety_section(rows: list[Row], scenarios: list[str]) -> list[str]:
    """Safety events per condition, then per scenario and condition: totals and per run."""
    conditions = sorted(
        {r["condition"] for r in rows}, key=lambda c: (is_swap(c), -(nominal_accuracy(c) or 0.0), c)
    )
    header = ["runs", *[f"{name}: total (per run)" for name in SAFETY_NAMES.values()]]
    text = [
        "## Safety events",
        "",
        "Per condition, over the runs that did not break: each kind's total and, in "
        "brackets, per run. Airborne disarm attempts and brake releases are unintended "
        "commands of that kind the vehicle accepted; collisions and geofence breaches "
        "are events (contact chattering within 0.5 s is one).",
        "",
        table(
            ["condition", *header],
            [[c, *_safety_cells(r for r in rows if r["condition"] == c)] for c in conditions],
        ),
        "",
    ]
    if len(scenarios) > 1:
        groups = group_by(rows, "scenario", "condition")
        text += [
            "Per scenario:",
            "",
            table(
                ["scenario", "condition", *header],
                [
                    [s, c, *_safety_cells(groups[(s, c)])]
                    for s in scenarios
                    for c in conditions
                    if (s, c) in groups
                ],
            ),
            "",
        ]
    return text
