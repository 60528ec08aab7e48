"""The report's section on each operator (seed) by success, with the loop's alerts when it
did not understand them."""

from __future__ import annotations

from simgesture.study.report.markdown import number, table
from simgesture.study.report.measures import measured
from simgesture.study.report.rates import Rate, success_rate
from simgesture.study.report.rows import Row, group_by, mean, unbroken

ALERT_AHEAD_S = 10.0  # s before a run failed by which the alert should have fired

HEADER = [
    "condition",
    "operator",
    "missions",
    "recall",
    "unintended / run",
    "alerts",
    "diagnosed not understood",
    "suspected",
    "failed missions",
]


def _operator_line(condition: str, seed: int, theirs: list[Row]) -> list[str]:
    """One operator's cells under one condition."""
    alerts = sum(int(r.get("alerts") or 0) for r in theirs)
    diagnosed = sum(int(r.get("diagnosed_not_understood") or 0) for r in theirs)
    causes = sorted({r["suspected_cause"] for r in theirs if r.get("suspected_cause")})
    failed = sorted(r["scenario"] for r in theirs if not r.get("success"))
    return [
        condition,
        str(seed),
        f"{sum(bool(r.get('success')) for r in theirs)}/{len(theirs)}",
        str(measured(theirs, "recall")),
        number(mean(r.get("unintended_commands") for r in theirs)),
        str(alerts),
        str(diagnosed),
        ", ".join(causes) or "—",
        ", ".join(failed) or "—",
    ]


def alert_section(rows: list[Row]) -> list[str]:
    """How the loop's "not understood" alert did against what the score knows: the failed
    runs it flagged at least ``ALERT_AHEAD_S`` before they failed, and the successful runs it
    fired in, each with its Wilson interval."""
    runs = unbroken(rows)
    failed = [r for r in runs if not r.get("success")]
    succeeded = [r for r in runs if r.get("success")]
    if not runs:
        return []
    flagged = sum(
        1
        for r in failed
        if r.get("first_alert_s") is not None
        and r.get("failed_at_s") is not None
        and r["first_alert_s"] <= r["failed_at_s"] - ALERT_AHEAD_S
    )
    fired = sum(1 for r in succeeded if int(r.get("alerts") or 0) > 0)
    return [
        "## The not-understood alert",
        "",
        f"Failed runs flagged at least {ALERT_AHEAD_S:g} s before they failed (a time-out, or "
        "a safety event), and successful runs the alert fired in, with their Wilson 95 % "
        "intervals.",
        "",
        table(
            ["failed runs flagged in time", "successful runs it fired in"],
            [[str(Rate(flagged, len(failed))), str(Rate(fired, len(succeeded)))]],
        ),
        "",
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
        "loop said, from what it observes, that it did not understand the operator. Diagnosed: "
        "the times the score's diagnostic, which reads the truth, found 3 gestures in a row "
        "not decided as performed, and what it suspected.",
        "",
        table(HEADER, lines),
        "",
    ]
