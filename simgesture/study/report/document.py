"""``report.md``: its title and counts, each section in turn, and the failed runs."""

from __future__ import annotations

from pathlib import Path

from simgesture.atomic import write_text
from simgesture.study.report.accuracy import accuracy_section
from simgesture.study.report.conditions import is_swap, nominal_accuracy, short_names
from simgesture.study.report.confusions import confusion_section
from simgesture.study.report.faults import fault_section
from simgesture.study.report.gestures import gesture_section
from simgesture.study.report.operators import alert_section, operator_section
from simgesture.study.report.rows import Row
from simgesture.study.report.safety import safety_section
from simgesture.study.report.summary import summary_section


def _heading(rows: list[Row], renamed: dict[str, str]) -> list[str]:
    """The title, what ran and broke, the decision rule and each shortened name in full."""
    scenarios = {r["scenario"] for r in rows}
    seeds = {r["seed"] for r in rows}
    broken = sum(1 for r in rows if r.get("error"))
    rules = sorted({r["rule"] for r in rows if r.get("rule")})
    return [
        "# Misclassification-impact study",
        "",
        f"{len(rows)} runs: {len(scenarios)} scenarios × "
        f"{len({r['condition'] for r in rows})} conditions × {len(seeds)} seeds"
        + (
            f"; {broken} broke with an error and are left out of the rates (listed at the end)."
            if broken
            else "."
        )
        + (f" Decision rule: {', '.join(rules)}." if rules else ""),
        "",
        *(
            [f"- `{name}`: `{full}`" for full, name in sorted(renamed.items())] + [""]
            if renamed
            else []
        ),
    ]


def _failure(row: Row) -> str:
    """What became of a failed run: its error, its failure reason or the goals it reached."""
    if row.get("error"):
        return f"error: {row['error']}"
    return (
        row.get("failure_reason") or f"goals {row.get('goals_completed')}/{row.get('goals_total')}"
    )


def _failed_runs(rows: list[Row]) -> list[str]:
    """Every run that did not succeed, with a link to its recording where it has one."""
    failed = [r for r in rows if not r.get("success")]
    if not failed:
        return []
    text = ["## Failed runs", ""]
    for r in failed:
        link = f" — [recording]({r['recording']})" if r.get("recording") else ""
        text.append(f"- {r['scenario']} / {r['condition']} / seed {r['seed']}: {_failure(r)}{link}")
    return [*text, ""]


def write_report(rows: list[Row], out: Path) -> Path:
    """``out/report.md`` with its figures beside it, each as PNG and SVG: ``success``,
    ``time`` (time to complete), ``accuracy`` (against the measured accuracy) and, in a study
    with a faults axis, ``faults`` (success against sensor faults). A
    condition naming a file is shown by the file's name where that is unambiguous."""
    names = short_names(r["condition"] for r in rows)
    renamed = {full: name for full, name in names.items() if name != full}
    rows = [{**r, "condition": names[r["condition"]]} for r in rows]
    scenarios = sorted({r["scenario"] for r in rows})
    conditions = sorted(
        {r["condition"] for r in rows if not is_swap(r["condition"])},
        key=lambda c: (-(nominal_accuracy(c) or 0.0), c),
    )
    text = _heading(rows, renamed)
    if conditions:
        text += summary_section(rows, conditions, scenarios, out)
        text += gesture_section(rows, conditions)
    text += accuracy_section(rows, scenarios, out)
    text += fault_section(rows, out)
    text += safety_section(rows, scenarios)
    text += confusion_section(rows)
    text += operator_section(rows, conditions)
    text += alert_section(rows)
    text += _failed_runs(rows)
    return write_text(out / "report.md", "\n".join(text))
