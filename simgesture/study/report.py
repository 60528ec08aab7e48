"""``report.md`` and its figures from a study's rows.

Success rates carry Wilson 95 % intervals (sound at 0 % and 100 %, unlike the normal
approximation). Targeted swaps are ranked by the drop in success against the oracle on the
same scenarios and seeds, then by the safety events they caused.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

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


def nominal_accuracy(condition: str) -> float | None:
    """The accuracy a condition stands for: 1 for the oracle, P for ``accuracy:P``."""
    if condition == "oracle":
        return 1.0
    if condition.startswith("accuracy:"):
        return float(condition.partition(":")[2])
    return None


def is_swap(condition: str) -> bool:
    return condition.startswith("swap:")


def _mean(values: Iterable[Any]) -> float:
    numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)
               and math.isfinite(v)]
    return float(np.mean(numbers)) if numbers else math.nan


def _by(rows: list[Row], *keys: str) -> dict[tuple, list[Row]]:
    groups: dict[tuple, list[Row]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[k] for k in keys)].append(row)
    return groups


SAFETY_TERMS = ("airborne_disarm_attempts", "unintended_brake_releases", "geofence_breaches",
                "collisions")


def criticality(rows: list[Row]) -> list[dict[str, Any]]:
    """One entry per swap condition, most critical first."""
    oracle = {(r["scenario"], r["seed"]): r for r in rows if r["condition"] == "oracle"}
    entries = []
    for (condition,), runs in _by([r for r in rows if is_swap(r["condition"])],
                                  "condition").items():
        paired = [oracle[(r["scenario"], r["seed"])] for r in runs
                  if (r["scenario"], r["seed"]) in oracle]
        rate, baseline = success_rate(runs), success_rate(paired)
        safety = {t: sum(int(r.get(t) or 0) for r in runs) for t in SAFETY_TERMS}
        entries.append({
            "condition": condition, "rate": rate,
            "drop": baseline.value - rate.value if paired else math.nan,
            "safety": safety,
            "closest": min((d for r in runs
                            if (d := r.get("closest_operator_distance_m")) is not None),
                           default=math.inf),
            "time": _mean(r.get("time_to_complete_s") for r in runs if r.get("success"))})
    entries.sort(key=lambda e: (-(e["drop"] if math.isfinite(e["drop"]) else -1),
                                -sum(e["safety"].values()), e["closest"]))
    return entries


def _figure_success(rows: list[Row], conditions: list[str], scenarios: list[str],
                    path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _by(rows, "scenario", "condition")
    width = 0.8 / max(1, len(conditions))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(scenarios)), 4.0))
    for i, condition in enumerate(conditions):
        rates = [success_rate(groups.get((s, condition), [])) for s in scenarios]
        values = np.array([r.value for r in rates])
        low = np.array([r.interval[0] for r in rates])
        high = np.array([r.interval[1] for r in rates])
        x = np.arange(len(scenarios)) + (i - (len(conditions) - 1) / 2) * width
        ax.bar(x, values, width, label=condition,
               yerr=np.clip(np.nan_to_num([values - low, high - values]), 0.0, None),
               capsize=2)
    ax.set_xticks(np.arange(len(scenarios)), scenarios, rotation=20, ha="right")
    ax.set_ylabel("mission success (95 % CI)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, ncol=min(4, len(conditions)))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _figure_accuracy(rows: list[Row], scenarios: list[str], path: Path) -> bool:
    """Success and time to complete against recognition accuracy; False without data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    graded = [r for r in rows if nominal_accuracy(r["condition"]) is not None]
    if not graded:
        return False
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.5, 6.5), sharex=True)
    for scenario in [*scenarios, None]:
        mine = [r for r in graded if scenario is None or r["scenario"] == scenario]
        levels = sorted({nominal_accuracy(r["condition"]) for r in mine})
        by_level = {a: [r for r in mine if nominal_accuracy(r["condition"]) == a]
                    for a in levels}
        style = {"color": "black", "linewidth": 2.5} if scenario is None else {"alpha": 0.6}
        label = "all scenarios" if scenario is None else scenario
        top.plot(levels, [success_rate(by_level[a]).value for a in levels], "o-",
                 label=label, **style)
        bottom.plot(levels, [_mean(r.get("time_to_complete_s") for r in by_level[a]
                                   if r.get("success")) for a in levels], "o-", **style)
    model = [r for r in rows if r["condition"].startswith("model")]
    if model:
        accuracy = _mean(r.get("recognition_accuracy") for r in model)
        top.plot([accuracy], [success_rate(model).value], "k*", markersize=14,
                 label="model (in-loop accuracy)")
    top.set_ylabel("mission success")
    top.set_ylim(-0.02, 1.05)
    top.legend(fontsize=7)
    bottom.set_ylabel("time to complete, s\n(successful runs)")
    bottom.set_xlabel("recognition accuracy (oracle = 1; accuracy:P = P)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _table(header: list[str], lines: list[list[str]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(out)


def _number(value: float, digits: int = 1) -> str:
    return f"{value:.{digits}f}" if math.isfinite(value) else "–"


def _gesture_section(rows: list[Row], conditions: list[str]) -> list[str]:
    """Per condition: what became of the operator's gestures, beside mission success."""
    lines = []
    for c in conditions:
        mine = [r for r in rows if r["condition"] == c and not r.get("error")]
        lines.append([c, str(success_rate(mine)),
                      _number(_mean(r.get("recall") for r in mine), 3),
                      _number(_mean(r.get("gestures_missed") for r in mine)),
                      _number(_mean(r.get("gestures_performed") for r in mine)),
                      _number(_mean(r.get("false_activations_per_null_minute") for r in mine),
                              2),
                      _number(_median(r.get("median_latency_from_end_s") for r in mine), 2)])
    return ["### The operator's gestures in the loop", "",
            "Recall: the share of the operator's deliberate gestures the recogniser decided "
            "as intended (a decision counts for the gesture being performed or that ended "
            "at most 2 s before). Missed: gestures with no decision at all. False "
            "activations: decisions during no gesture, per minute of Null. Latency: from "
            "the end of a gesture to its first intended decision (median of the runs' "
            "medians; negative when decided before the operator finished). Means per run.",
            "",
            _table(["condition", "success", "recall", "missed / run", "performed / run",
                    "FA / Null min", "latency from end (s)"], lines), ""]


def _median(values: Iterable[Any]) -> float:
    numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)
               and math.isfinite(v)]
    return float(np.median(numbers)) if numbers else math.nan


def write_report(rows: list[Row], out: Path) -> Path:
    """``out/report.md`` with ``success.png`` and ``accuracy.png`` beside it."""
    scenarios = sorted({r["scenario"] for r in rows})
    conditions = sorted({r["condition"] for r in rows if not is_swap(r["condition"])},
                        key=lambda c: (-(nominal_accuracy(c) or 0.0), c))
    seeds = sorted({r["seed"] for r in rows})
    groups = _by(rows, "scenario", "condition")
    broken = sum(1 for r in rows if r.get("error"))
    rules = sorted({r["rule"] for r in rows if r.get("rule")})
    text = ["# Misclassification-impact study", "",
            f"{len(rows)} runs: {len(scenarios)} scenarios × "
            f"{len({r['condition'] for r in rows})} conditions × {len(seeds)} seeds"
            + (f"; {broken} broke with an error and are left out of the rates (listed at "
               "the end)." if broken else ".")
            + (f" Decision rule: {', '.join(rules)}." if rules else ""), ""]
    if conditions:
        _figure_success(rows, conditions, scenarios, out / "success.png")
        text += ["## Mission success by scenario and condition", "",
                 "Success rate with its Wilson 95 % interval.", ""]
        lines = [[s, *[str(success_rate(groups.get((s, c), []))) for c in conditions]]
                 for s in scenarios]
        lines.append(["**all**", *[str(success_rate(r for r in rows if r["condition"] == c))
                                   for c in conditions]])
        text += [_table(["scenario", *conditions], lines), "", "![success](success.png)", ""]
        text += ["Mean time to complete (s, successful runs) and in-loop recognition accuracy:",
                 ""]
        lines = [[c, _number(_mean(r.get("time_to_complete_s") for r in rows
                                   if r["condition"] == c and r.get("success"))),
                  _number(_mean(r.get("recognition_accuracy") for r in rows
                                if r["condition"] == c), 3),
                  _number(_mean(r.get("unintended_commands") for r in rows
                                if r["condition"] == c), 2)]
                 for c in conditions]
        text += [_table(["condition", "time to complete", "in-loop accuracy",
                         "unintended commands / run"], lines), ""]
        text += _gesture_section(rows, conditions)
    if _figure_accuracy(rows, scenarios, out / "accuracy.png"):
        text += ["## Success and time against recognition accuracy", "",
                 "![accuracy](accuracy.png)", ""]
    ranked = criticality(rows)
    if ranked and not any(r["condition"] == "oracle" for r in rows):
        text += ["No oracle runs to compare the swaps with: add `oracle` to the conditions "
                 "for the drop in success.", ""]
    if ranked:
        text += ["## Criticality of targeted confusions", "",
                 "Each swap reads one gesture as another (with the given probability) and "
                 "everything else correctly. Drop: oracle success minus swap success on the "
                 "same scenarios and seeds (percentage points). Ranked by drop, then by "
                 "safety events.", ""]
        lines = [[e["condition"].removeprefix("swap:"), str(e["rate"]),
                  _number(100 * e["drop"], 0),
                  *[str(e["safety"][t]) for t in SAFETY_TERMS], _number(e["closest"], 2),
                  _number(e["time"])] for e in ranked]
        text += [_table(["confusion", "success", "drop (pp)", "airborne disarm attempts",
                         "brake releases", "geofence breaches", "collisions",
                         "closest to operator (m)", "time (s)"], lines), ""]
    failed = [r for r in rows if not r.get("success")]
    if failed:
        text += ["## Failed runs", ""]
        for r in failed:
            what = f"error: {r['error']}" if r.get("error") else (
                r.get("failure_reason")
                or f"goals {r.get('goals_completed')}/{r.get('goals_total')}")
            link = f" — [recording]({r['recording']})" if r.get("recording") else ""
            text.append(f"- {r['scenario']} / {r['condition']} / seed {r['seed']}: "
                        f"{what}{link}")
        text.append("")
    path = out / "report.md"
    path.write_text("\n".join(text))
    return path
