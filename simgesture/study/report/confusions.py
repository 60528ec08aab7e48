"""Targeted confusions (swaps) ranked by how critical they are: the drop in success against
the oracle on the same scenarios and seeds, then the safety events they caused."""

from __future__ import annotations

import math
from typing import Any

from simgesture.study.report.conditions import is_swap
from simgesture.study.report.markdown import number, table
from simgesture.study.report.rates import success_rate
from simgesture.study.report.rows import Row, group_by, mean
from simgesture.study.report.safety import SAFETY_TERMS

NO_ORACLE = [
    "No oracle runs to compare the swaps with: add `oracle` to the conditions "
    "for the drop in success.",
    "",
]
HEADER = [
    "confusion",
    "success",
    "drop (pp)",
    "airborne disarm attempts",
    "brake releases",
    "geofence breaches",
    "collisions",
    "closest to operator (m)",
    "time (s)",
]


def _entry(condition: str, runs: list[Row], oracle: dict[tuple, Row]) -> dict[str, Any]:
    """One swap's success, drop against the oracle's paired runs, safety, closest approach
    and mean time to complete."""
    paired = [
        oracle[(r["scenario"], r["seed"])] for r in runs if (r["scenario"], r["seed"]) in oracle
    ]
    rate, baseline = success_rate(runs), success_rate(paired)
    return {
        "condition": condition,
        "rate": rate,
        "drop": baseline.value - rate.value if paired else math.nan,
        "safety": {t: sum(int(r.get(t) or 0) for r in runs) for t in SAFETY_TERMS},
        "closest": min(
            (d for r in runs if (d := r.get("closest_operator_distance_m")) is not None),
            default=math.inf,
        ),
        "time": mean(r.get("time_to_complete_s") for r in runs if r.get("success")),
    }


def criticality(rows: list[Row]) -> list[dict[str, Any]]:
    """One entry per swap condition, most critical first."""
    oracle = {(r["scenario"], r["seed"]): r for r in rows if r["condition"] == "oracle"}
    swaps = group_by([r for r in rows if is_swap(r["condition"])], "condition")
    entries = [_entry(condition, runs, oracle) for (condition,), runs in swaps.items()]
    entries.sort(
        key=lambda e: (
            -(e["drop"] if math.isfinite(e["drop"]) else -1),
            -sum(e["safety"].values()),
            e["closest"],
        )
    )
    return entries


def _criticality_line(entry: dict[str, Any]) -> list[str]:
    return [
        entry["condition"].removeprefix("swap:"),
        str(entry["rate"]),
        number(100 * entry["drop"], 0),
        *[str(entry["safety"][t]) for t in SAFETY_TERMS],
        number(entry["closest"], 2),
        number(entry["time"]),
    ]


def confusion_section(rows: list[Row]) -> list[str]:
    """The swaps ranked by criticality; nothing in a study without swaps."""
    ranked = criticality(rows)
    if not ranked:
        return []
    no_oracle = not any(r["condition"] == "oracle" for r in rows)
    return [
        *(NO_ORACLE if no_oracle else []),
        "## Criticality of targeted confusions",
        "",
        "Each swap reads one gesture as another (with the given probability) and "
        "everything else correctly. Drop: oracle success minus swap success on the "
        "same scenarios and seeds (percentage points). Ranked by drop, then by "
        "safety events.",
        "",
        table(HEADER, [_criticality_line(e) for e in ranked]),
        "",
    ]
