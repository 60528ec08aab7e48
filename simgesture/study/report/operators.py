"""The report's section on each operator (seed) by success, with the loop's alerts when it
did not understand them."""

from __future__ import annotations

from simgesture.study.report.markdown import number, table
from simgesture.study.report.measures import measured
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, group_by, mean, unbroken

HEADER = [
    "condition",
    "operator",
    "missions",
    "recall",
    "unintended / run",
    "not-understood alerts",
    "suspected",
    "failed missions",
]


def _operator_line(condition: str, seed: int, theirs: list[Row]) -> list[str]:
    """One operator's cells under one condition."""
    alerts = sum(int(r.get("not_understood_alerts") or 0) for r in theirs)
    causes = sorted({r["suspected_cause"] for r in theirs if r.get("suspected_cause")})
    failed = sorted(r["scenario"] for r in theirs if not r.get("success"))
    return [
        condition,
        str(seed),
        f"{sum(bool(r.get('success')) for r in theirs)}/{len(theirs)}",
        str(measured(theirs, "recall")),
        number(mean(r.get("unintended_commands") for r in theirs)),
        str(alerts),
        ", ".join(causes) or "—",
        ", ".join(failed) or "—",
    ]


def operator_section(rows: list[Row], conditions: list[str]) -> list[str]:
    """Per condition, every operator (seed) by success, worst first, with what the loop said
    when it did not understand them."""
    lines = []
    for c in conditions:
        people = group_by(unbroken(r for r in rows if r["condition"] == c), "seed")
        ranked = sorted(people.items(), key=lambda kv: (success_rate(kv[1]).value, kv[0]))
        lines += [_operator_line(c, seed, theirs) for (seed,), theirs in ranked]
    return [
        "## Operators by success",
        "",
        "Each seed is one operator. Worst first within each condition. Alerts: the times the "
        "loop said it did not understand the operator (3 gestures in a row not decided as "
        "performed), and what it suspected.",
        "",
        table(HEADER, lines),
        "",
    ]
