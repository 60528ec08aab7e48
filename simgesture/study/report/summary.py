"""The report's summary per scenario and condition: mission success, time to complete,
command accuracy and unintended commands, with their figures."""

from __future__ import annotations

from pathlib import Path

from simgesture.study.report.markdown import number, quartiles, table
from simgesture.study.report.measures import command_accuracy, completion_times
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, group_by, mean, unbroken
from simgesture.study.report.summary_figures import figure_success, figure_time


def _success_table(rows: list[Row], conditions: list[str], scenarios: list[str]) -> str:
    """Success per scenario and condition, then over every scenario."""
    groups = group_by(rows, "scenario", "condition")
    lines = [
        [s, *[str(success_rate(groups.get((s, c), []))) for c in conditions]] for s in scenarios
    ]
    lines.append(
        [
            "**all**",
            *[str(success_rate(r for r in rows if r["condition"] == c)) for c in conditions],
        ]
    )
    return table(["scenario", *conditions], lines)


def _condition_table(rows: list[Row], conditions: list[str]) -> str:
    """Per condition: time to complete, command accuracy and unintended commands per run."""
    lines = []
    for c in conditions:
        mine = [r for r in rows if r["condition"] == c]
        accuracy, commands, silent = command_accuracy(mine)
        lines.append(
            [
                c,
                quartiles(completion_times(mine)),
                f"{number(accuracy, 3)} (n={commands}"
                + (f"; {silent} runs accepted none" if silent else "")
                + ")",
                number(mean(r.get("unintended_commands") for r in unbroken(mine)), 2),
            ]
        )
    return table(
        ["condition", "time to complete", "command accuracy", "unintended commands / run"],
        lines,
    )


def _time_table(rows: list[Row], conditions: list[str], scenarios: list[str]) -> str:
    """Time to complete per scenario and condition."""
    groups = group_by(rows, "scenario", "condition")
    lines = [
        [s, *[quartiles(completion_times(groups.get((s, c), []))) for c in conditions]]
        for s in scenarios
    ]
    return table(["scenario", *conditions], lines)


def summary_section(
    rows: list[Row], conditions: list[str], scenarios: list[str], out: Path
) -> list[str]:
    """The success and time tables, with ``success.png`` and ``time.png`` drawn in ``out``."""
    figure_success(rows, conditions, scenarios, out / "success.png")
    text = [
        "## Mission success by scenario and condition",
        "",
        "Success rate with its Wilson 95 % interval and n, the runs that did not "
        "break. Every figure is also beside its PNG as SVG.",
        "",
        _success_table(rows, conditions, scenarios),
        "",
        "![success](success.png)",
        "",
        "Time to complete (s, successful runs): median [Q1, Q3] (n = successful "
        "runs that completed); command accuracy: the share of every accepted "
        "command that was intended, pooled over the runs (n = commands; runs that "
        "accepted no command are counted beside it, not dropped).",
        "",
        _condition_table(rows, conditions),
        "",
        "Per scenario, time to complete (s): median [Q1, Q3] (n):",
        "",
        _time_table(rows, conditions, scenarios),
        "",
    ]
    if figure_time(rows, conditions, scenarios, out / "time.png"):
        text += ["![time to complete](time.png)", ""]
    return text
