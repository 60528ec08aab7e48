"""A checkpoint's operating points chosen on a dataset, and the trade-off they make
(``simgesture operating-points CHECKPOINT DATA --out DIR``).

The sessions chosen with ``--sessions`` (all by default) are replayed to choose the per-class
margins (``operating_points.select_operating_points``); every other session is held out and
only evaluated. Printed: per class, the margins the loop uses today and the chosen ones, with
the recall and unwanted decisions (false activations and misreadings) per Null minute each
achieves on the selection sessions, then recall, false activations and unwanted decisions
overall, on the selection and on the held-out sessions. Written to ``DIR``:
``operating_points.json`` (what ``info["operating_points"]`` gets, plus today's figures and
the held-out ones) and ``tradeoff.png`` (recall against unwanted decisions per Null minute as
one offset is added to every class's margin, for today's margins and the chosen ones, each
marked at offset 0). ``--rule`` chooses them for the agreement rule (the default) or the
evidence rule. ``--write CKPT`` saves a copy of the checkpoint with the operating points (each
rule's are kept apart, ``operating_points.points_key``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import save_figure
from simgesture.jsonio import write_json
from simgesture.recognition.decisions.operating_points import (
    OperatingPoints,
    Targets,
    current_margins,
    select_operating_points,
)
from simgesture.recognition.decisions.replay import (
    HopScores,
    LoopCounts,
    loop_counts,
    with_margins,
)
from simgesture.recognition.decisions.rules import DecisionSettings
from simgesture.recognition.model.checkpoint import Recognizer

OFFSETS = np.arange(-3.0, 6.01, 0.5)
# Evidence accumulates over hops: its margins are several windows' worth, and so are its steps.
EVIDENCE_OFFSETS = 4.0 * OFFSETS


def sweep(
    sessions: Sequence[HopScores],
    settings: DecisionSettings,
    margins: np.ndarray,
    offsets: np.ndarray = OFFSETS,
) -> tuple[np.ndarray, np.ndarray]:
    """(recall, unwanted decisions per Null minute) with each offset added to every margin."""
    counts = [
        loop_counts(sessions, with_margins(settings, np.maximum(0.0, margins + d))) for d in offsets
    ]
    return (
        np.array([c.overall_recall for c in counts]),
        np.array([c.overall_unwanted_per_min for c in counts]),
    )


def tradeoff_png(
    curves: dict[str, tuple[np.ndarray, np.ndarray]],
    offsets: np.ndarray,
    targets: Targets,
    path: Path,
    title: str,
) -> Path:
    """Recall against unwanted decisions per Null minute, one line per curve, each marked
    where its offset is 0; the targets as dashed lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(7, 4.5))
    zero = int(np.argmin(np.abs(offsets)))
    for label, (recall, unwanted) in curves.items():
        (line,) = axes.plot(unwanted, recall, marker=".", label=f"{label} + offset")
        axes.plot(
            unwanted[zero],
            recall[zero],
            marker="*",
            markersize=14,
            color=line.get_color(),
            linestyle="none",
            label=f"{label} (offset 0)",
        )
    axes.axhline(targets.recall, color="grey", linestyle="--", linewidth=1)
    axes.axvline(targets.unwanted_per_min, color="grey", linestyle="--", linewidth=1)
    axes.set_xscale("symlog", linthresh=0.1)
    axes.set_xlabel(
        "unwanted decisions (false activations and misreadings) per Null minute (all classes)"
    )
    axes.set_ylabel(f"recall within {targets.credit_s:g} s of the gesture's end")
    axes.set_xlim(left=0.0)
    axes.set_ylim(0, 1.02)
    axes.set_title(title)
    axes.grid(alpha=0.3)
    axes.legend(loc="lower right", fontsize=8)
    figure.tight_layout()
    save_figure(figure, path, dpi=120)
    plt.close(figure)
    return path


def table(
    classes: Sequence[str], current: np.ndarray, today: LoopCounts, points: OperatingPoints
) -> str:
    """Per class: today's margin, recall and unwanted decisions per Null minute, then the
    chosen ones and the status."""
    lines = [
        f"{'class':20s} {'today':>6s} {'recall':>6s} {'unw/min':>7s}   {'chosen':>6s} "
        f"{'recall':>6s} {'unw/min':>7s} {'budget':>7s}  status"
    ]
    for i, name in enumerate(classes):
        p = points.points[name]
        lines.append(
            f"{name + (' *' if p.dangerous else ''):20s} {current[i]:6.2f} "
            f"{today.recall[i]:6.2f} {today.unwanted_per_min[i]:7.2f}   {p.margin:6.2f} "
            f"{p.recall:6.2f} {p.unwanted_per_min:7.2f} {p.budget_per_min:7.3f}  {p.status}"
        )
    lines.append("(* dangerous pair: the stricter budget; unw/min: unwanted decisions / Null min)")
    return "\n".join(lines)


def _overall(counts: LoopCounts) -> dict[str, float]:
    return {
        "recall": counts.overall_recall,
        "fa_per_min": counts.overall_fa_per_min,
        "fa_per_hour": 60.0 * counts.overall_fa_per_min,
        "unwanted_per_min": counts.overall_unwanted_per_min,
        "null_minutes": counts.null_minutes,
        "instances": int(counts.instances.sum()),
    }


def run(
    recognizer: Recognizer,
    hops: dict[str, HopScores],
    select: list[str],
    out: Path,
    settings: DecisionSettings,
    targets: Targets,
) -> dict[str, Any]:
    """Choose on ``select``, evaluate today's and the chosen margins, write ``out``."""
    chosen_on = [hops[k] for k in select]
    held_out = [h for k, h in hops.items() if k not in select]
    current = current_margins(recognizer, settings)
    points = select_operating_points(chosen_on, recognizer.classes, settings, targets, current)
    chosen = np.array(points.margins)
    report: dict[str, Any] = {
        "selection_sessions": select,
        "held_out_sessions": [h.key for h in held_out],
    }
    for name, margins in (("today", current), ("chosen", chosen)):
        settings_now = with_margins(settings, margins)
        report[name] = {
            "margins": dict(zip(recognizer.classes, margins.tolist(), strict=True)),
            "selection": _overall(loop_counts(chosen_on, settings_now)),
        }
        if held_out:
            report[name]["held_out"] = _overall(loop_counts(held_out, settings_now))
    report["table"] = table(
        recognizer.classes, current, loop_counts(chosen_on, with_margins(settings, current)), points
    )
    offsets = EVIDENCE_OFFSETS if settings.rule == "evidence" else OFFSETS
    curves = {
        name: sweep(chosen_on, settings, margins, offsets)
        for name, margins in (("today's margins", current), ("chosen margins", chosen))
    }
    report["figure"] = str(
        tradeoff_png(
            curves,
            offsets,
            targets,
            out / "tradeoff.png",
            f"{settings.rule} rule: trade-off on {len(chosen_on)} session(s)",
        )
    )
    report["operating_points"] = points.to_info()
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "operating_points.json", report)
    return report
