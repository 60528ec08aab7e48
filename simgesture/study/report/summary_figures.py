"""``success.png`` and ``time.png``: mission success and time to complete per scenario and
condition."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from simgesture.study.report.measures import completion_times
from simgesture.study.report.plotting import legend_above, offsets, pyplot, save
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, group_by


def figure_success(
    rows: list[Row], conditions: list[str], scenarios: list[str], path: Path
) -> None:
    """Grouped bars: success per scenario and condition, Wilson 95 % intervals, n above each
    bar, the legend above the axes (off the data)."""
    plt = pyplot()
    groups = group_by(rows, "scenario", "condition")
    width = 0.8 / max(1, len(conditions))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(conditions) * len(scenarios) + 2), 4.2))
    for x, condition in zip(offsets(len(conditions), width), conditions, strict=True):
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
    legend_above(ax, len(conditions))
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)


def figure_time(rows: list[Row], conditions: list[str], scenarios: list[str], path: Path) -> bool:
    """Box plots with every run's point over them: time to complete per scenario and
    condition, successful runs only, n under each box; False without a completed run."""
    groups = group_by(rows, "scenario", "condition")
    times = {
        (s, c): completion_times(groups.get((s, c), [])) for s in scenarios for c in conditions
    }
    if not any(times.values()):
        return False
    plt = pyplot()
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    width = 0.8 / max(1, len(conditions))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(conditions) * len(scenarios) + 2), 4.2))
    rng = np.random.default_rng(0)  # the strip's jitter, the same every time
    highest = max(max(v) for v in times.values() if v)
    for i, (x, condition) in enumerate(
        zip(offsets(len(conditions), width), conditions, strict=True)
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
    legend_above(ax, len(conditions))
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return True
