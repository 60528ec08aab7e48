"""The report's section on success and time to complete against the measured in-loop
recall, and its figure ``accuracy.png``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.study.report.conditions import is_swap, names_rule, nominal_accuracy
from simgesture.study.report.measures import completion_times, measured
from simgesture.study.report.plotting import pyplot, save
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, group_by, unbroken

MARKERS = ("s", "^", "D", "v", "P", "X", "<", ">")
LINESTYLES = ("-", "--", "-.", ":")
# Behind the scenarios, wide and grey: a halo round them where they agree
POOLED_STYLE = {
    "color": "0.55",
    "marker": "o",
    "markersize": 14,
    "markerfacecolor": "none",
    "markeredgewidth": 1.8,
    "linestyle": "-",
    "linewidth": 4.0,
    "alpha": 0.8,
    "zorder": 1,
    "elinewidth": 1.6,
}


def _scenario_style(k: int, colours: list[str]) -> dict[str, Any]:
    """The ``k``-th scenario's line: the later the smaller and the higher, so that
    coinciding points nest."""
    return {
        "color": colours[k % len(colours)],
        "marker": MARKERS[k % len(MARKERS)],
        "markersize": max(4.0, 10.0 - 2.0 * k),
        "linestyle": LINESTYLES[k % len(LINESTYLES)],
        "linewidth": 1.2,
        "zorder": 3 + k,
        "elinewidth": 0.8,
    }


def _other_style(j: int, scenarios: int, colours: list[str]) -> dict[str, Any]:
    """The ``j``-th ungraded condition's pooled star."""
    return {
        "color": "black" if j == 0 else colours[(scenarios + j) % len(colours)],
        "marker": "*",
        "markersize": 13,
        "linestyle": "none",
        "zorder": 4,
        "elinewidth": 0.8,
    }


def _draw(
    top: Any, bottom: Any, points: list[list[Row]], style: dict[str, Any], label: str
) -> None:
    """One series on both axes: a point per group of runs, success above, time below."""
    xs, xerr, ys, yerr, ts, terr = [], [], [], [[], []], [], [[], []]
    for runs in points:
        recall = measured(runs, "recall")
        rate = success_rate(runs)
        low, high = rate.interval
        times = completion_times(runs)
        q1, median, q3 = np.percentile(times, [25, 50, 75]) if times else (math.nan,) * 3
        xs.append(recall.mean)
        xerr.append(recall.error)
        ys.append(rate.value)
        yerr[0].append(max(0.0, rate.value - low))
        yerr[1].append(max(0.0, high - rate.value))
        ts.append(median)
        terr[0].append(median - q1)
        terr[1].append(q3 - median)
    top.errorbar(xs, ys, xerr=xerr, yerr=yerr, label=label, capsize=2, **style)
    bottom.errorbar(xs, ts, xerr=xerr, yerr=terr, capsize=2, **style)


def _draw_graded(
    top: Any, bottom: Any, graded: list[Row], scenarios: list[str], colours: list[str]
) -> None:
    """The pooled line, then one line per scenario, over the graded conditions in order of
    their set accuracy."""
    for i, scenario in enumerate([None, *scenarios]):
        mine = [r for r in graded if scenario is None or r["scenario"] == scenario]
        by_level = group_by(mine, "condition")
        levels = sorted(by_level, key=lambda c: nominal_accuracy(c[0]) or 0.0)
        if scenario is None:
            style, label = POOLED_STYLE, "all scenarios (pooled)"
        else:
            style, label = _scenario_style(i - 1, colours), scenario
        _draw(top, bottom, [by_level[c] for c in levels], style, label)


def figure_accuracy(rows: list[Row], scenarios: list[str], path: Path) -> bool:
    """Success (Wilson 95 % CI) and time to complete (median, IQR) against the measured
    in-loop recall (mean ± SE over every run: a run that recognised nothing is at 0), one
    line per scenario over the graded conditions (oracle, accuracy:P) in order of their set
    accuracy, all scenarios pooled behind them; any other condition but a swap (a model, a
    condition naming its rule) as a pooled star. False without a graded or model condition."""
    usable = unbroken(r for r in rows if not is_swap(r["condition"]))
    graded = [
        r
        for r in usable
        if nominal_accuracy(r["condition"]) is not None and not names_rule(r["condition"])
    ]  # a line: one rule, the study's
    others = sorted({r["condition"] for r in usable} - {r["condition"] for r in graded})
    if not graded and not others:
        return False
    plt = pyplot()
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 7.0), sharex=True)
    if graded:
        _draw_graded(top, bottom, graded, scenarios, colours)
    for j, condition in enumerate(others):
        runs = [r for r in usable if r["condition"] == condition]
        _draw(
            top, bottom, [runs], _other_style(j, len(scenarios), colours), f"{condition} (pooled)"
        )
    top.set_ylabel("mission success (Wilson 95 % CI)")
    top.set_ylim(-0.03, 1.05)
    top.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.01), frameon=False, ncol=3)
    bottom.set_ylabel("time to complete, s\n(successful runs: median, IQR)")
    bottom.set_xlabel(
        "measured in-loop recall (gestures decided as intended;\nmean ± SE over every "
        "run); lines join oracle and accuracy:P in order of the set P"
    )
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return True


def accuracy_section(rows: list[Row], scenarios: list[str], out: Path) -> list[str]:
    """The figure against measured recall, drawn in ``out``, and its caption; nothing where
    there is no condition to draw."""
    if not figure_accuracy(rows, scenarios, out / "accuracy.png"):
        return []
    return [
        "## Success and time against measured recall",
        "",
        "The x axis is the in-loop recall the runs measured (`recall`, mean ± SE "
        "over every run, a run that recognised nothing at 0), not the accuracy a "
        "condition sets; success carries its Wilson 95 % interval, time its "
        "median and IQR.",
        "",
        "![accuracy](accuracy.png)",
        "",
    ]
