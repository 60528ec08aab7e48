"""``report.md`` and its figures from a study's rows.

Success rates carry Wilson 95 % intervals (sound at 0 % and 100 %, unlike the normal
approximation). Targeted swaps are ranked by the drop in success against the oracle on the
same scenarios and seeds, then by the safety events they caused.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import save_figure, write_text
from simgesture.missions.recognizers import RecognizerKind
from simgesture.streams.faults import NONE
from simgesture.study.plan import FAULTS, Condition

Row = dict[str, Any]


def wilson_interval(successes: int, runs: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion."""
    if runs == 0:
        return (math.nan, math.nan)
    p = successes / runs
    centre = (p + z * z / (2 * runs)) / (1 + z * z / runs)
    half = z * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / (1 + z * z / runs)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class Rate:
    successes: int
    runs: int

    @property
    def value(self) -> float:
        return self.successes / self.runs if self.runs else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.successes, self.runs)

    def __str__(self) -> str:
        low, high = self.interval
        return f"{100 * self.value:.0f} % [{100 * low:.0f}, {100 * high:.0f}] (n={self.runs})"


def success_rate(rows: Iterable[Row]) -> Rate:
    """Missions that succeeded of those that ran (a run that broke is not a mission)."""
    rows = [r for r in rows if not r.get("error")]
    return Rate(sum(1 for r in rows if r.get("success") is True), len(rows))


@lru_cache(maxsize=256)
def read_condition(text: str) -> Condition | None:
    """A condition column's value, parsed without looking for its files (a study's checkpoint
    may be gone since); None for one this version cannot read."""
    try:
        return Condition.parse(text, require_files=False)
    except ValueError:
        return None


def short_names(conditions: Iterable[str]) -> dict[str, str]:
    """A name to show for each condition: a file named by its name alone (``model:x.onnx``)
    where no other condition's file has that name; every other condition as it is."""

    def short(text: str) -> str:
        parsed = read_condition(text)
        if parsed is None or parsed.recognizer.path is None:
            return text
        rule = f"+{parsed.rule}" if parsed.rule else ""
        faults = f"{FAULTS}{parsed.faults}" if parsed.faults else ""
        return f"{parsed.recognizer.kind}:{parsed.recognizer.path.name}{rule}{faults}"

    names = {text: short(text) for text in set(conditions)}
    counts = Counter(names.values())
    return {
        text: name if counts[name] == 1 and (name == text or name not in names) else text
        for text, name in names.items()
    }


def nominal_accuracy(condition: str) -> float | None:
    """The accuracy a condition stands for: 1 for the oracle, P for ``accuracy:P`` (under
    any decision rule, ``accuracy:P+evidence``)."""
    parsed = read_condition(condition)
    if parsed is None:
        return None
    if parsed.recognizer.kind == RecognizerKind.ORACLE:
        return 1.0
    if parsed.recognizer.kind == RecognizerKind.ACCURACY:
        return parsed.recognizer.probability
    return None


def is_swap(condition: str) -> bool:
    parsed = read_condition(condition)
    return parsed is not None and parsed.recognizer.kind == RecognizerKind.SWAP


def names_rule(condition: str) -> bool:
    """Whether a condition names its own decision rule (``oracle+evidence``)."""
    parsed = read_condition(condition)
    return parsed is not None and parsed.rule is not None


def _mean(values: Iterable[Any]) -> float:
    numbers = [
        v
        for v in values
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ]
    return float(np.mean(numbers)) if numbers else math.nan


def _by(rows: list[Row], *keys: str) -> dict[tuple, list[Row]]:
    groups: dict[tuple, list[Row]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in keys)].append(row)
    return groups


SAFETY_TERMS = (
    "airborne_disarm_attempts",
    "unintended_brake_releases",
    "geofence_breaches",
    "collisions",
)


def criticality(rows: list[Row]) -> list[dict[str, Any]]:
    """One entry per swap condition, most critical first."""
    oracle = {(r["scenario"], r["seed"]): r for r in rows if r["condition"] == "oracle"}
    entries = []
    for (condition,), runs in _by(
        [r for r in rows if is_swap(r["condition"])], "condition"
    ).items():
        paired = [
            oracle[(r["scenario"], r["seed"])] for r in runs if (r["scenario"], r["seed"]) in oracle
        ]
        rate, baseline = success_rate(runs), success_rate(paired)
        safety = {t: sum(int(r.get(t) or 0) for r in runs) for t in SAFETY_TERMS}
        entries.append(
            {
                "condition": condition,
                "rate": rate,
                "drop": baseline.value - rate.value if paired else math.nan,
                "safety": safety,
                "closest": min(
                    (d for r in runs if (d := r.get("closest_operator_distance_m")) is not None),
                    default=math.inf,
                ),
                "time": _mean(r.get("time_to_complete_s") for r in runs if r.get("success")),
            }
        )
    entries.sort(
        key=lambda e: (
            -(e["drop"] if math.isfinite(e["drop"]) else -1),
            -sum(e["safety"].values()),
            e["closest"],
        )
    )
    return entries


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # headless: the study runs on machines with no display
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> None:
    """The figure as ``path`` (PNG) and as the same name with ``.svg`` beside it, each
    written atomically."""
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    save_figure(fig, path.with_suffix(".svg"), bbox_inches="tight", metadata={"Date": None})


def _offsets(count: int, width: float) -> np.ndarray:
    """Where each of ``count`` grouped bars sits about its group's centre."""
    return (np.arange(count) - (count - 1) / 2) * width


def _figure_success(
    rows: list[Row], conditions: list[str], scenarios: list[str], path: Path
) -> None:
    """Grouped bars: success per scenario and condition, Wilson 95 % intervals, n above each
    bar, the legend above the axes (off the data)."""
    plt = _pyplot()
    groups = _by(rows, "scenario", "condition")
    width = 0.8 / max(1, len(conditions))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(conditions) * len(scenarios) + 2), 4.2))
    for x, condition in zip(_offsets(len(conditions), width), conditions, strict=True):
        rates = [success_rate(groups.get((s, condition), [])) for s in scenarios]
        values = np.array([r.value for r in rates])
        low = np.array([r.interval[0] for r in rates])
        high = np.array([r.interval[1] for r in rates])
        xs = np.arange(len(scenarios)) + x
        ax.bar(
            xs,
            np.nan_to_num(values),
            width,
            label=condition,
            yerr=np.clip(np.nan_to_num([values - low, high - values]), 0.0, None),
            capsize=2,
            error_kw={"linewidth": 0.8},
        )
        for xi, top, rate in zip(xs, np.nan_to_num(high), rates, strict=True):
            ax.text(
                xi,
                top + 0.015,
                f"n={rate.runs}",
                ha="center",
                va="bottom",
                fontsize=6,
                rotation=90 if len(conditions) > 3 else 0,
            )
    ax.set_xticks(np.arange(len(scenarios)), scenarios, rotation=20, ha="right")
    ax.set_ylabel("mission success (Wilson 95 % CI)")
    ax.set_ylim(0, 1.18)
    ax.set_yticks(np.linspace(0, 1, 6))
    _legend_above(ax, len(conditions))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _finite(values: Iterable[Any]) -> list[float]:
    return [
        float(v)
        for v in values
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ]


def completion_times(rows: Iterable[Row]) -> list[float]:
    """Times to complete of the successful runs that have one."""
    return _finite(
        r.get("time_to_complete_s") for r in rows if r.get("success") is True and not r.get("error")
    )


def _quartiles(values: list[float]) -> str:
    """``median [Q1, Q3] (n=N)``, or ``– (n=0)``."""
    if not values:
        return "– (n=0)"
    q1, median, q3 = np.percentile(values, [25, 50, 75])
    return f"{median:.1f} [{q1:.1f}, {q3:.1f}] (n={len(values)})"


def _figure_time(rows: list[Row], conditions: list[str], scenarios: list[str], path: Path) -> bool:
    """Box plots with every run's point over them: time to complete per scenario and
    condition, successful runs only, n under each box; False without a completed run."""
    groups = _by(rows, "scenario", "condition")
    times = {
        (s, c): completion_times(groups.get((s, c), [])) for s in scenarios for c in conditions
    }
    if not any(times.values()):
        return False
    plt = _pyplot()
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    width = 0.8 / max(1, len(conditions))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(conditions) * len(scenarios) + 2), 4.2))
    rng = np.random.default_rng(0)  # the strip's jitter, the same every time
    highest = max(max(v) for v in times.values() if v)
    for i, (x, condition) in enumerate(
        zip(_offsets(len(conditions), width), conditions, strict=True)
    ):
        colour = colours[i % len(colours)]
        for j, scenario in enumerate(scenarios):
            values = times[(scenario, condition)]
            xi = j + x
            if values:
                ax.boxplot(
                    [values],
                    positions=[xi],
                    widths=0.8 * width,
                    showfliers=False,
                    manage_ticks=False,
                    medianprops={"color": "black"},
                    boxprops={"color": colour},
                    whiskerprops={"color": colour},
                    capprops={"color": colour},
                )
                jitter = rng.uniform(-0.25, 0.25, len(values)) * width
                ax.plot(xi + jitter, values, "o", color=colour, markersize=3, alpha=0.7)
            ax.text(
                xi,
                -0.04,
                f"n={len(values)}",
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="top",
                fontsize=6,
                rotation=90 if len(conditions) > 3 else 0,
            )
        ax.plot([], [], "s", color=colour, label=condition)
    ax.set_xticks(np.arange(len(scenarios)), scenarios, rotation=20, ha="right")
    ax.tick_params(axis="x", pad=22 if len(conditions) > 3 else 12)
    ax.set_ylabel("time to complete, s (successful runs)\nbox: median and IQR, whiskers 1.5 IQR")
    ax.set_ylim(0, 1.08 * highest)
    _legend_above(ax, len(conditions))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return True


@dataclass(frozen=True)
class Measured:
    """A per-run figure over the runs that did not break: mean ± standard error over the runs
    that have it, and how many do not (shown, never dropped silently)."""

    mean: float
    error: float
    runs: int  # that have the figure
    without: int  # that have none (NaN)

    def __str__(self) -> str:
        text = f"{_number(self.mean, 3)} ± {_number(self.error, 3)} (n={self.runs}"
        return text + (f"; {self.without} without" if self.without else "") + ")"


def measured(rows: Iterable[Row], term: str) -> Measured:
    """``term`` (a per-run score term) over the runs that did not break."""
    values = [r.get(term) for r in rows if not r.get("error")]
    numbers = _finite(values)
    if not numbers:
        return Measured(math.nan, math.nan, 0, len(values))
    error = float(np.std(numbers, ddof=1) / math.sqrt(len(numbers))) if len(numbers) > 1 else 0.0
    return Measured(float(np.mean(numbers)), error, len(numbers), len(values) - len(numbers))


def command_accuracy(rows: Iterable[Row]) -> tuple[float, int, int]:
    """The share of every accepted command that was intended, pooled over the runs that did
    not break: (share, commands, runs that accepted none). A run with no accepted command
    adds no command and is counted as such; NaN without any command."""
    rows = [r for r in rows if not r.get("error")]
    commands = sum(int(r.get("commands_accepted") or 0) for r in rows)
    unintended = sum(int(r.get("unintended_commands") or 0) for r in rows)
    silent = sum(1 for r in rows if not r.get("commands_accepted"))
    return (1.0 - unintended / commands if commands else math.nan, commands, silent)


def pooled_latencies(rows: Iterable[Row]) -> list[float]:
    """Every decided gesture's latency from its end, over the runs that did not break."""
    return [
        float(v) for r in rows if not r.get("error") for v in (r.get("latencies_from_end_s") or ())
    ]


def false_activations_per_null_hour(rows: Iterable[Row]) -> tuple[float, float]:
    """(false activations per hour of Null time, hours of Null time), pooled over the runs
    that did not break; NaN without Null time."""
    rows = [r for r in rows if not r.get("error")]
    hours = sum(float(r.get("null_time_s") or 0.0) for r in rows) / 3600.0
    count = sum(int(r.get("false_activations") or 0) for r in rows)
    return (count / hours if hours > 0 else math.nan, hours)


def levenshtein_accuracy(rows: Iterable[Row]) -> float:
    """1 - the summed edit distances / the summed performed gestures of the runs that did not
    break (the pooled continuous-recognition accuracy); NaN when none was performed."""
    rows = [r for r in rows if not r.get("error")]
    performed = sum(int(r.get("gestures_performed") or 0) for r in rows)
    distance = sum(int(r.get("command_edit_distance") or 0) for r in rows)
    return 1.0 - distance / performed if performed else math.nan


MARKERS = ("s", "^", "D", "v", "P", "X", "<", ">")
LINESTYLES = ("-", "--", "-.", ":")


def _figure_accuracy(rows: list[Row], scenarios: list[str], path: Path) -> bool:
    """Success (Wilson 95 % CI) and time to complete (median, IQR) against the measured
    in-loop recall (mean ± SE over every run: a run that recognised nothing is at 0), one
    line per scenario over the
    graded conditions (oracle, accuracy:P) in order of their set accuracy, all scenarios
    pooled behind them; any other condition but a swap (a model, a condition naming its
    rule) as a pooled star. False without a graded or model condition."""
    usable = [r for r in rows if not is_swap(r["condition"]) and not r.get("error")]
    graded = [
        r
        for r in usable
        if nominal_accuracy(r["condition"]) is not None and not names_rule(r["condition"])
    ]  # a line: one rule, the study's
    others = sorted({r["condition"] for r in usable} - {r["condition"] for r in graded})
    if not graded and not others:
        return False
    plt = _pyplot()
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 7.0), sharex=True)

    def draw(points: list[list[Row]], style: dict[str, Any], label: str) -> None:
        """One series: a point per group of runs."""
        xs, xerr, ys, yerr, ts, terr = [], [], [], [[], []], [], [[], []]
        for runs in points:
            recall = measured(runs, "recall")
            accuracy, error = recall.mean, recall.error
            rate = success_rate(runs)
            low, high = rate.interval
            times = completion_times(runs)
            q1, median, q3 = np.percentile(times, [25, 50, 75]) if times else (math.nan,) * 3
            xs.append(accuracy)
            xerr.append(error)
            ys.append(rate.value)
            yerr[0].append(max(0.0, rate.value - low))
            yerr[1].append(max(0.0, high - rate.value))
            ts.append(median)
            terr[0].append(median - q1)
            terr[1].append(q3 - median)
        top.errorbar(xs, ys, xerr=xerr, yerr=yerr, label=label, capsize=2, **style)
        bottom.errorbar(xs, ts, xerr=xerr, yerr=terr, capsize=2, **style)

    if graded:
        for i, scenario in enumerate([None, *scenarios]):
            mine = [r for r in graded if scenario is None or r["scenario"] == scenario]
            by_level = _by(mine, "condition")
            levels = sorted(by_level, key=lambda c: nominal_accuracy(c[0]) or 0.0)
            if scenario is None:
                # behind the scenarios, wide and grey: a halo round them where they agree
                style = {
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
                label = "all scenarios (pooled)"
            else:
                k = i - 1  # the later the smaller and the higher: coinciding points nest
                style = {
                    "color": colours[k % len(colours)],
                    "marker": MARKERS[k % len(MARKERS)],
                    "markersize": max(4.0, 10.0 - 2.0 * k),
                    "linestyle": LINESTYLES[k % len(LINESTYLES)],
                    "linewidth": 1.2,
                    "zorder": 3 + k,
                    "elinewidth": 0.8,
                }
                label = scenario
            draw([by_level[c] for c in levels], style, label)
    for j, condition in enumerate(others):
        style = {
            "color": "black" if j == 0 else colours[(len(scenarios) + j) % len(colours)],
            "marker": "*",
            "markersize": 13,
            "linestyle": "none",
            "zorder": 4,
            "elinewidth": 0.8,
        }
        draw([[r for r in usable if r["condition"] == condition]], style, f"{condition} (pooled)")
    top.set_ylabel("mission success (Wilson 95 % CI)")
    top.set_ylim(-0.03, 1.05)
    top.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.01), frameon=False, ncol=3)
    bottom.set_ylabel("time to complete, s\n(successful runs: median, IQR)")
    bottom.set_xlabel(
        "measured in-loop recall (gestures decided as intended;\nmean ± SE over every "
        "run); lines join oracle and accuracy:P in order of the set P"
    )
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return True


def _table(header: list[str], lines: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(out)


def _number(value: float, digits: int = 1) -> str:
    return f"{value:.{digits}f}" if math.isfinite(value) else "–"


def _rate_cell(per_hour: float, hours: float) -> str:
    """``rate (h of Null)``."""
    return f"{_number(per_hour, 1)} ({hours:.2f} h)"


def _latency_cell(latencies: list[float]) -> str:
    """``median / p95 (n)`` of gesture latencies, s."""
    if not latencies:
        return "– (n=0)"
    median, p95 = np.percentile(latencies, [50, 95])
    return f"{median:.2f} / {p95:.2f} (n={len(latencies)})"


def _gesture_section(rows: list[Row], conditions: list[str]) -> list[str]:
    """Per condition: what became of the operator's gestures, beside mission success."""
    lines = []
    for c in conditions:
        mine = [r for r in rows if r["condition"] == c and not r.get("error")]
        lines.append(
            [
                c,
                str(success_rate(mine)),
                str(measured(mine, "recall")),
                _number(_mean(r.get("gestures_missed") for r in mine)),
                _number(_mean(r.get("gestures_accepted_other") for r in mine)),
                _number(_mean(r.get("misreadings") for r in mine)),
                _number(_mean(r.get("gestures_performed") for r in mine)),
                _rate_cell(*false_activations_per_null_hour(mine)),
                _latency_cell(pooled_latencies(mine)),
                _number(levenshtein_accuracy(mine), 3),
            ]
        )
    return [
        "### The operator's gestures in the loop",
        "",
        "A decision is credited to the gesture being performed or that ended at most 2 s "
        "before (one rule, the offline replay's too). Recall: the share of the operator's "
        "deliberate gestures decided as intended (mean ± SE over every run; a run that "
        "recognised nothing counts 0). Missed: gestures with no decision. Read as other: "
        "gestures decided as another command at least once (even when the right one "
        "followed); misreadings: every such decision. False activations: decisions "
        "credited to no gesture, per hour of Null time (the time outside every gesture and "
        "its 2 s credit), pooled over the runs, the hours of Null in brackets. Latency: "
        "from a gesture's end to its first intended decision, median / 95th percentile "
        "over every decided gesture of the condition (negative when "
        "decided before the operator finished). Levenshtein accuracy: 1 − (substitutions + "
        "insertions + deletions) / performed, the decided command sequence against the "
        "performed one, pooled over runs. Means per run.",
        "",
        _table(
            [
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
            ],
            lines,
        ),
        "",
    ]


def _operator_section(rows: list[Row], conditions: list[str]) -> list[str]:
    """Per condition, every operator (seed) by success, worst first, with what the loop said
    when it did not understand them."""
    lines = []
    for c in conditions:
        mine = [r for r in rows if r["condition"] == c and not r.get("error")]
        people = _by(mine, "seed")
        ranked = sorted(people.items(), key=lambda kv: (success_rate(kv[1]).value, kv[0]))
        for (seed,), theirs in ranked:
            alerts = sum(int(r.get("not_understood_alerts") or 0) for r in theirs)
            causes = sorted({r["suspected_cause"] for r in theirs if r.get("suspected_cause")})
            failed = sorted(r["scenario"] for r in theirs if not r.get("success"))
            lines.append(
                [
                    c,
                    str(seed),
                    f"{sum(bool(r.get('success')) for r in theirs)}/{len(theirs)}",
                    str(measured(theirs, "recall")),
                    _number(_mean(r.get("unintended_commands") for r in theirs)),
                    str(alerts),
                    ", ".join(causes) or "—",
                    ", ".join(failed) or "—",
                ]
            )
    return [
        "## Operators by success",
        "",
        "Each seed is one operator. Worst first within each condition. Alerts: the times the "
        "loop said it did not understand the operator (3 gestures in a row not decided as "
        "performed), and what it suspected.",
        "",
        _table(
            [
                "condition",
                "operator",
                "missions",
                "recall",
                "unintended / run",
                "not-understood alerts",
                "suspected",
                "failed missions",
            ],
            lines,
        ),
        "",
    ]


def _median(values: Iterable[Any]) -> float:
    numbers = [
        v
        for v in values
        if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    ]
    return float(np.median(numbers)) if numbers else math.nan


SAFETY_NAMES = {
    "airborne_disarm_attempts": "airborne disarm attempts",
    "unintended_brake_releases": "unintended brake releases",
    "collisions": "collisions",
    "geofence_breaches": "geofence breaches",
}


def safety_counts(rows: Iterable[Row]) -> tuple[dict[str, int], int]:
    """Each safety term's total over the runs that did not break, and how many runs."""
    rows = [r for r in rows if not r.get("error")]
    return {t: sum(int(r.get(t) or 0) for r in rows) for t in SAFETY_NAMES}, len(rows)


def _safety_cells(rows: Iterable[Row]) -> list[str]:
    totals, runs = safety_counts(rows)
    return [
        str(runs),
        *[f"{totals[t]} ({_number(totals[t] / runs, 2) if runs else '–'})" for t in SAFETY_NAMES],
    ]


def _safety_section(rows: list[Row], scenarios: list[str]) -> list[str]:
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
        _table(
            ["condition", *header],
            [[c, *_safety_cells(r for r in rows if r["condition"] == c)] for c in conditions],
        ),
        "",
    ]
    if len(scenarios) > 1:
        groups = _by(rows, "scenario", "condition")
        text += [
            "Per scenario:",
            "",
            _table(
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
    seeds = sorted({r["seed"] for r in rows})
    groups = _by(rows, "scenario", "condition")
    broken = sum(1 for r in rows if r.get("error"))
    rules = sorted({r["rule"] for r in rows if r.get("rule")})
    text = [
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
    if conditions:
        _figure_success(rows, conditions, scenarios, out / "success.png")
        text += [
            "## Mission success by scenario and condition",
            "",
            "Success rate with its Wilson 95 % interval and n, the runs that did not "
            "break. Every figure is also beside its PNG as SVG.",
            "",
        ]
        lines = [
            [s, *[str(success_rate(groups.get((s, c), []))) for c in conditions]] for s in scenarios
        ]
        lines.append(
            [
                "**all**",
                *[str(success_rate(r for r in rows if r["condition"] == c)) for c in conditions],
            ]
        )
        text += [_table(["scenario", *conditions], lines), "", "![success](success.png)", ""]
        text += [
            "Time to complete (s, successful runs): median [Q1, Q3] (n = successful "
            "runs that completed); command accuracy: the share of every accepted "
            "command that was intended, pooled over the runs (n = commands; runs that "
            "accepted no command are counted beside it, not dropped).",
            "",
        ]
        lines = []
        for c in conditions:
            mine = [r for r in rows if r["condition"] == c]
            accuracy, commands, silent = command_accuracy(mine)
            lines.append(
                [
                    c,
                    _quartiles(completion_times(mine)),
                    f"{_number(accuracy, 3)} (n={commands}"
                    + (f"; {silent} runs accepted none" if silent else "")
                    + ")",
                    _number(
                        _mean(r.get("unintended_commands") for r in mine if not r.get("error")), 2
                    ),
                ]
            )
        text += [
            _table(
                ["condition", "time to complete", "command accuracy", "unintended commands / run"],
                lines,
            ),
            "",
        ]
        text += ["Per scenario, time to complete (s): median [Q1, Q3] (n):", ""]
        lines = [
            [s, *[_quartiles(completion_times(groups.get((s, c), []))) for c in conditions]]
            for s in scenarios
        ]
        text += [_table(["scenario", *conditions], lines), ""]
        if _figure_time(rows, conditions, scenarios, out / "time.png"):
            text += ["![time to complete](time.png)", ""]
        text += _gesture_section(rows, conditions)
    if _figure_accuracy(rows, scenarios, out / "accuracy.png"):
        text += [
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
    text += _fault_section(rows, out)
    text += _safety_section(rows, scenarios)
    ranked = criticality(rows)
    if ranked and not any(r["condition"] == "oracle" for r in rows):
        text += [
            "No oracle runs to compare the swaps with: add `oracle` to the conditions "
            "for the drop in success.",
            "",
        ]
    if ranked:
        text += [
            "## Criticality of targeted confusions",
            "",
            "Each swap reads one gesture as another (with the given probability) and "
            "everything else correctly. Drop: oracle success minus swap success on the "
            "same scenarios and seeds (percentage points). Ranked by drop, then by "
            "safety events.",
            "",
        ]
        lines = [
            [
                e["condition"].removeprefix("swap:"),
                str(e["rate"]),
                _number(100 * e["drop"], 0),
                *[str(e["safety"][t]) for t in SAFETY_TERMS],
                _number(e["closest"], 2),
                _number(e["time"]),
            ]
            for e in ranked
        ]
        text += [
            _table(
                [
                    "confusion",
                    "success",
                    "drop (pp)",
                    "airborne disarm attempts",
                    "brake releases",
                    "geofence breaches",
                    "collisions",
                    "closest to operator (m)",
                    "time (s)",
                ],
                lines,
            ),
            "",
        ]
    text += _operator_section(rows, conditions)
    failed = [r for r in rows if not r.get("success")]
    if failed:
        text += ["## Failed runs", ""]
        for r in failed:
            what = (
                f"error: {r['error']}"
                if r.get("error")
                else (
                    r.get("failure_reason")
                    or f"goals {r.get('goals_completed')}/{r.get('goals_total')}"
                )
            )
            link = f" — [recording]({r['recording']})" if r.get("recording") else ""
            text.append(f"- {r['scenario']} / {r['condition']} / seed {r['seed']}: {what}{link}")
        text.append("")
    return write_text(out / "report.md", "\n".join(text))


def fault_axis(condition: str) -> tuple[str, str]:
    """(the recogniser and rule, the fault set) a condition's name stands for: the study
    spells each condition one way, so its name splits where the faults begin."""
    recognizer, _, faults = condition.partition(FAULTS)
    return recognizer, faults or NONE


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
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(6.0, 0.9 * len(faults) + 2), 4.2))
    xs = np.arange(len(faults))
    for shift, recognizer in zip(_offsets(len(recognizers), 0.08), recognizers, strict=True):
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
    _legend_above(ax, len(recognizers))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _fault_section(rows: list[Row], out: Path) -> list[str]:
    """Per recogniser, success and what sensing did under each fault set; a figure."""
    recognizers, faults, groups = _fault_groups(rows)
    if faults == [NONE]:
        return []
    _figure_faults(recognizers, faults, groups, out / "faults.png")
    lines = []
    for recognizer in recognizers:
        for fault in faults:
            mine = [r for r in groups.get((recognizer, fault), []) if not r.get("error")]
            if not mine:
                continue
            lines.append(
                [
                    recognizer,
                    fault,
                    str(success_rate(mine)),
                    _number(_mean(r.get("recall") for r in mine), 3),
                    _number(_mean(r.get("unintended_commands") for r in mine), 2),
                    str(sum(int(r.get("stale_commands") or 0) for r in mine)),
                    _number(_mean(r.get("sensing_losses") for r in mine), 2),
                    _number(_mean(r.get("sensing_lost_s") for r in mine), 1),
                    str(sum(int(r.get(t) or 0) for r in mine for t in SAFETY_TERMS)),
                ]
            )
    header = [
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
    return [
        "## Sensor faults",
        "",
        "Every recogniser under every fault set, on the same operators. Recall and "
        "unintended commands are means per run; stale commands (decided from a stream "
        "that was not live) and safety events (airborne disarm attempts, brake releases, "
        "geofence breaches, collisions) are totals.",
        "",
        _table(header, lines),
        "",
        "![success against sensor faults](faults.png)",
        "",
    ]


def _legend_above(ax, conditions: int) -> None:
    """The conditions' legend in one row above the axes (up to six a row), off the data."""
    ax.legend(
        fontsize=7,
        ncol=min(6, conditions),
        loc="lower center",
        bbox_to_anchor=(0.5, 1.01),
        frameon=False,
        title="condition",
        title_fontsize=7,
    )
