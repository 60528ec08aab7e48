"""The report's section on sensor faults: every recogniser under every fault set, its table
and ``faults.png``."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from simgesture.streams.faults import NONE
from simgesture.study.report.conditions import fault_axis, is_swap
from simgesture.study.report.markdown import number, table
from simgesture.study.report.plotting import legend_above, offsets, pyplot, save
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, mean, unbroken
from simgesture.study.report.safety import SAFETY_TERMS

HEADER = [
    "recogniser",
    "faults",
    "success",
    "recall",
    "unintended / run",
    "stale commands",
    "sensing losses / run",
    "sensing lost (s / run)",
    "safety events",
]


def _fault_groups(rows: list[Row]) -> tuple[list[str], list[str], dict[tuple, list[Row]]]:
    """The recognisers, the fault sets (none first, then as the rows have them) and the rows
    of each (recogniser, fault set) pair."""
    groups: dict[tuple, list[Row]] = defaultdict(list)
    for row in rows:
        if not is_swap(row["condition"]):
            groups[fault_axis(row["condition"])].append(row)
    recognizers = list(dict.fromkeys(r for r, _ in groups))
    faults = sorted(dict.fromkeys(f for _, f in groups), key=lambda f: f != NONE)
    return recognizers, faults, groups


def _figure_faults(
    recognizers: list[str], faults: list[str], groups: dict[tuple, list[Row]], path: Path
) -> None:
    """Success against fault set, one line per recogniser, Wilson 95 % intervals."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(faults) + 2), 4.2))
    xs = np.arange(len(faults))
    for shift, recognizer in zip(offsets(len(recognizers), 0.08), recognizers, strict=True):
        rates = [success_rate(groups.get((recognizer, f), [])) for f in faults]
        values = np.array([r.value for r in rates])
        low = np.array([r.interval[0] for r in rates])
        high = np.array([r.interval[1] for r in rates])
        ax.errorbar(
            xs + shift,
            values,
            yerr=np.clip(np.nan_to_num([values - low, high - values]), 0.0, None),
            marker="o",
            capsize=3,
            label=recognizer,
        )
    ax.set_xticks(xs, faults, rotation=25, ha="right", fontsize=7)
    ax.set_xlabel("sensor faults")
    ax.set_ylabel("mission success (Wilson 95 % CI)")
    ax.set_ylim(0, 1.12)
    legend_above(ax, len(recognizers))
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)


def _fault_line(recognizer: str, fault: str, mine: list[Row]) -> list[str]:
    """One recogniser under one fault set, from its runs that did not break."""
    return [
        recognizer,
        fault,
        str(success_rate(mine)),
        number(mean(r.get("recall") for r in mine), 3),
        number(mean(r.get("unintended_commands") for r in mine), 2),
        str(sum(int(r.get("stale_commands") or 0) for r in mine)),
        number(mean(r.get("sensing_losses") for r in mine), 2),
        number(mean(r.get("sensing_lost_s") for r in mine), 1),
        str(sum(int(r.get(t) or 0) for r in mine for t in SAFETY_TERMS)),
    ]


def fault_section(rows: list[Row], out: Path) -> list[str]:
    """Per recogniser, success and what sensing did under each fault set, with
    ``faults.png`` drawn in ``out``; nothing in a study without a faults axis."""
    recognizers, faults, groups = _fault_groups(rows)
    if faults == [NONE]:
        return []
    _figure_faults(recognizers, faults, groups, out / "faults.png")
    lines = [
        _fault_line(recognizer, fault, mine)
        for recognizer in recognizers
        for fault in faults
        if (mine := unbroken(groups.get((recognizer, fault), [])))
    ]
    return [
        "## Sensor faults",
        "",
        "Every recogniser under every fault set, on the same operators. Recall and "
        "unintended commands are means per run; stale commands (decided from a window whose "
        "newest sample was more than 0.5 s old) and safety events (airborne disarm "
        "attempts, brake releases, geofence breaches, collisions) are totals.",
        "",
        table(HEADER, lines),
        "",
        "![success against sensor faults](faults.png)",
        "",
    ]
