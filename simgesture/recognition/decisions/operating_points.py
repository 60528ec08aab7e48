"""Per-class margin thresholds chosen for the loop's objective, on replayed validation sessions.

The objective (``Targets``): each class's deliberate gestures decided within ``credit_s`` of
their end with recall >= ``recall``, at <= ``unwanted_per_min`` unwanted decisions (false
activations and misreadings, ``recognition.crediting``) per Null minute summed over classes.
That total is split into per-class budgets: every class gets the same share, except the
classes of the dangerous pairs (the harmful side of each: ``DANGEROUS_CLASSES``), whose share
is ``dangerous_share`` of the others'.

The rule (``select_operating_points``), a coordinate search over the replayed decision rule:
for each class in turn, the other margins held, every candidate threshold (cuts between the
margins at which the class tops a window) is replayed, and
- a dangerous class takes, among the thresholds within its budget, the fewest false
  unwanted decisions that reach the recall target; when none reaches it, the highest recall within
  the budget (the budget is hard: recall gives way);
- any other class takes the fewest unwanted decisions that reach the recall target; when
  none reaches it, the highest recall (recall comes first, its budget is soft);
- ties go to the threshold nearest the middle of the tied range (the widest gap on both sides).
Two passes, as classes interact through agreement and the refractory period. Then, while the
total exceeds ``unwanted_per_min``, the non-dangerous class furthest over its budget falls back to
its best point within it. Every class reports its status: "met", or which target it missed;
a class without validation instances, or one no threshold lets through even once, keeps its
fallback margin (nothing on the validation sessions says where to put it).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from simgesture.recognition.decisions.evidence import unreset
from simgesture.recognition.decisions.replay import (
    HopScores,
    LoopCounts,
    hop_scores,
    loop_counts,
    with_margins,
)
from simgesture.recognition.decisions.rules import (
    DecisionSettings,
    leads,
    with_null_column,
)
from simgesture.recognition.decisions.targets import Targets
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.streams.types import Manifest, Session

MET = "met"


@dataclass(frozen=True)
class OperatingPoint:
    margin: float
    recall: float  # on the validation sessions; NaN without instances
    unwanted_per_min: float  # false activations and misreadings of the class per Null minute
    budget_per_min: float
    dangerous: bool
    status: str  # MET, or the target(s) missed


@dataclass(frozen=True)
class OperatingPoints:
    """The chosen per-class margins and what they achieved on the validation sessions."""

    points: dict[str, OperatingPoint]  # in class order
    settings: DecisionSettings  # the rule they were chosen for (margins aside)
    targets: Targets
    recall: float  # over all instances
    fa_per_min: float  # false activations, summed over classes
    unwanted_per_min: float  # false activations and misreadings, summed over classes
    null_minutes: float
    instances: int

    @property
    def margins(self) -> tuple[float, ...]:
        return tuple(p.margin for p in self.points.values())

    def to_info(self) -> dict[str, Any]:
        """Plain values for a checkpoint's ``info["operating_points"]``."""
        s, t = self.settings, self.targets
        return {
            "classes": {c: asdict(p) for c, p in self.points.items()},
            "rule": {
                "rule": s.rule,
                "hop_s": s.hop_s,
                "min_probability": s.min_probability,
                "agreement": list(s.agreement),
                "refractory_s": s.refractory_s,
                "half_life_s": s.half_life_s,
                "evidence_cap": s.evidence_cap,
                "null_margins": None if s.null_margins is None else list(s.null_margins),
            },
            "targets": {
                "recall": t.recall,
                "unwanted_per_min": t.unwanted_per_min,
                "dangerous_share": t.dangerous_share,
                "credit_s": t.credit_s,
                "dangerous": sorted(t.dangerous),
            },
            "validation": {
                "recall": self.recall,
                "fa_per_min": self.fa_per_min,
                "unwanted_per_min": self.unwanted_per_min,
                "null_minutes": self.null_minutes,
                "instances": self.instances,
            },
        }


def points_key(rule: str) -> str:
    """Where a checkpoint's ``info`` keeps the operating points chosen for ``rule``."""
    return "operating_points" if rule == "agreement" else f"operating_points_{rule}"


def stored_margins(
    info: dict[str, Any], classes: Sequence[str], rule: str = "agreement"
) -> tuple[float, ...] | None:
    """The per-class margins of a checkpoint's operating points for ``rule``, in class order;
    None when it has none."""
    stored = info.get(points_key(rule))
    if not stored:
        return None
    points = stored.get("classes", {})
    missing = [c for c in classes if c not in points]
    if missing:
        raise ValueError(f"checkpoint's {points_key(rule)} lack {', '.join(missing)}")
    return tuple(float(points[c]["margin"]) for c in classes)


def null_margins(
    info: dict[str, Any], classes: Sequence[str], floor: float
) -> tuple[tuple[float, ...] | None, float]:
    """The older calibration of a checkpoint (margins against Null, ``info``'s
    ``rejection_margins`` per class or one ``null_margin``) as (class margins or None, the
    floor under them)."""
    calibrated = info.get("rejection_margins")
    if calibrated:
        missing = [c for c in classes if c not in calibrated]
        if missing:
            raise ValueError(f"checkpoint's rejection_margins lack {', '.join(missing)}")
        return tuple(float(calibrated[c]) for c in classes), floor
    if info.get("null_margin") is not None:  # checkpoints calibrated before per class
        return None, max(floor, float(info["null_margin"]))
    return None, floor


def loop_settings(
    info: dict[str, Any], classes: Sequence[str], settings: DecisionSettings
) -> DecisionSettings:
    """``settings`` with a checkpoint's own margins for its rule, as missions use them: its
    operating points when it has them (no floor under them; for the evidence rule, with the
    leak, cap and Null margins they were chosen for), else, for the agreement rule, its Null
    calibration above the rule's ``min_margin``. The evidence rule has no older calibration
    to fall back on: a checkpoint without evidence operating points is an error."""
    chosen = stored_margins(info, classes, settings.rule)
    if chosen is not None:
        if settings.rule == "evidence":
            rule = info[points_key("evidence")].get("rule", {})
            null = rule.get("null_margins")
            settings = replace(
                settings,
                half_life_s=float(rule.get("half_life_s", settings.half_life_s)),
                evidence_cap=float(rule.get("evidence_cap", settings.evidence_cap)),
                null_margins=None if null is None else tuple(map(float, null)),
            )
        return with_margins(settings, chosen)
    if settings.rule == "evidence":
        raise ValueError(
            "the checkpoint has no operating points for the evidence rule: "
            "choose them with `simgesture operating-points CKPT DATA --rule "
            "evidence --write NEW_CKPT`, or give the scenario's recognizer a "
            "min_margin"
        )
    class_margins, floor = null_margins(info, classes, settings.min_margin)
    return replace(settings, min_margin=floor, class_margins=class_margins)


def _leads(hops: HopScores, settings: DecisionSettings) -> tuple[np.ndarray, np.ndarray]:
    """Per hop, the class the rule would lean to and its lead: the window's own (agreement)
    or the accumulated evidence's, never reset (evidence)."""
    if settings.rule == "evidence":
        return leads(unreset(hops.scores, settings, hops.null))
    return leads(with_null_column(hops.scores, hops.null))


def candidate_margins(
    sessions: Sequence[HopScores],
    index: int,
    settings: DecisionSettings = DecisionSettings(),
    count: int = 32,
) -> np.ndarray:
    """Thresholds worth trying for class ``index``: 0, cuts half-way between the distinct
    leads of the hops it leads (at most ``count``, spread by rank), and one above all."""
    values = []
    for hops in sessions:
        top, lead = _leads(hops, settings)
        values.append(lead[top == index])
    unique = np.unique(np.concatenate(values))
    if len(unique) == 0:
        return np.zeros(1)
    cuts = (unique[:-1] + unique[1:]) / 2
    if len(cuts) > count:
        cuts = cuts[np.round(np.linspace(0, len(cuts) - 1, count)).astype(int)]
    return np.unique(np.concatenate([[0.0], cuts, [unique[-1] + 1.0]]))


def choose(
    margins: np.ndarray,
    recall: np.ndarray,
    unwanted: np.ndarray,
    target: float,
    budget: float | None,
) -> int:
    """Index of the chosen threshold on one class's curve (see the module docstring);
    ``budget`` None: a soft budget (recall first)."""
    within = np.ones(len(margins), bool) if budget is None else unwanted <= budget + 1e-12
    meets = within & (recall >= target - 1e-12)
    if meets.any():
        pool, keys = meets, (-recall, unwanted)  # fewest unwanted decisions, then most recall
    else:
        pool, keys = within, (unwanted, -recall)  # most recall, then fewest unwanted decisions
    order = np.lexsort(keys)  # last key first
    order = order[pool[order]]
    best = order[0]
    tied = np.flatnonzero(pool & (unwanted == unwanted[best]) & (recall == recall[best]))
    middle = (margins[tied].min() + margins[tied].max()) / 2
    return int(tied[np.argmin(np.abs(margins[tied] - middle))])


def _curve(
    sessions: Sequence[HopScores],
    settings: DecisionSettings,
    margins: np.ndarray,
    index: int,
    candidates: np.ndarray,
    credit_s: float,
) -> tuple[np.ndarray, ...]:
    recall, unwanted = np.empty(len(candidates)), np.empty(len(candidates))
    for i, value in enumerate(candidates):
        trial = margins.copy()
        trial[index] = value
        counts = loop_counts(sessions, with_margins(settings, trial), credit_s)
        recall[i], unwanted[i] = counts.recall[index], counts.unwanted_per_min[index]
    return recall, unwanted


def select_operating_points(
    sessions: Sequence[HopScores],
    classes: Sequence[str],
    settings: DecisionSettings | None = None,
    targets: Targets | None = None,
    fallback: Sequence[float] | None = None,
    passes: int = 2,
) -> OperatingPoints:
    """Per-class margins for the loop's objective on ``sessions`` (see the module docstring).
    ``fallback``: the start of the search and the margin of a class without instances
    (default: the rule's ``min_margin``). Default settings and targets: the rule's and the
    issue's."""
    settings, targets = settings or DecisionSettings(), targets or Targets()
    n = len(classes)
    if sessions and sessions[0].scores.shape[1] != n:
        raise ValueError(f"hop scores have {sessions[0].scores.shape[1]} classes, expected {n}")
    margins = np.array(fallback if fallback is not None else [settings.min_margin] * n, float)
    instances = loop_counts(sessions, with_margins(settings, margins), targets.credit_s).instances
    budgets = targets.budgets(classes)
    dangerous = np.array([c in targets.dangerous for c in classes])
    curves: dict[int, tuple[np.ndarray, ...]] = {}
    for _ in range(passes):
        for index in np.flatnonzero(instances > 0):
            candidates = candidate_margins(sessions, index, settings)
            recall, unwanted = _curve(
                sessions, settings, margins, index, candidates, targets.credit_s
            )
            if recall.max() == 0:
                continue  # never decided at any threshold: no evidence to move its margin
            budget = budgets[index] if dangerous[index] else None
            chosen = choose(candidates, recall, unwanted, targets.recall, budget)
            margins[index] = candidates[chosen]
            curves[index] = (candidates, recall, unwanted)
    counts = loop_counts(sessions, with_margins(settings, margins), targets.credit_s)
    while counts.overall_unwanted_per_min > targets.unwanted_per_min + 1e-12:
        over = [
            (counts.unwanted_per_min[i] - budgets[i], i)
            for i in curves
            if not dangerous[i] and counts.unwanted_per_min[i] > budgets[i] + 1e-12
        ]
        if not over:
            break  # nothing left to give way: the total target is reported as missed
        index = max(over)[1]
        candidates, recall, unwanted = curves[index]
        chosen = choose(candidates, recall, unwanted, targets.recall, budgets[index])
        margins[index] = candidates[chosen]
        del curves[index]  # each class gives way once
        counts = loop_counts(sessions, with_margins(settings, margins), targets.credit_s)
    return _summarise(classes, margins, counts, budgets, dangerous, settings, targets)


def _status(recall: float, unwanted: float, budget: float, target: float) -> str:
    if np.isnan(recall):
        return "no validation instances"
    missed = [
        what
        for what, bad in (
            ("recall below target", recall < target - 1e-12),
            ("over budget", unwanted > budget + 1e-12),
        )
        if bad
    ]
    return ", ".join(missed) or MET


def _summarise(
    classes: Sequence[str],
    margins: np.ndarray,
    counts: LoopCounts,
    budgets: np.ndarray,
    dangerous: np.ndarray,
    settings: DecisionSettings,
    targets: Targets,
) -> OperatingPoints:
    points = {}
    for i, name in enumerate(classes):
        recall, unwanted = float(counts.recall[i]), float(counts.unwanted_per_min[i])
        points[name] = OperatingPoint(
            float(margins[i]),
            recall,
            unwanted,
            float(budgets[i]),
            bool(dangerous[i]),
            _status(recall, unwanted, budgets[i], targets.recall),
        )
    return OperatingPoints(
        points,
        replace(settings, class_margins=None),
        targets,
        counts.overall_recall,
        counts.overall_fa_per_min,
        counts.overall_unwanted_per_min,
        counts.null_minutes,
        int(counts.instances.sum()),
    )


def current_margins(recognizer: Recognizer, settings: DecisionSettings) -> np.ndarray:
    """(N,) the margin each class needs in the loop today under ``settings.rule``
    (``loop_settings``, floor applied); for an evidence rule not yet calibrated, the rule's
    own ``min_margin``."""
    n = len(recognizer.classes)
    if (
        settings.rule == "evidence"
        and stored_margins(recognizer.info, recognizer.classes, "evidence") is None
    ):
        return settings.margins(n)
    return loop_settings(recognizer.info, recognizer.classes, settings).margins(n)


def calibration_settings(
    info: dict[str, Any], classes: Sequence[str], rule: str, has_null: bool = False
) -> DecisionSettings:
    """The rule's default settings to choose operating points under; for the evidence rule of
    a recogniser without a Null class (``has_null``), with the checkpoint's Null calibration
    (``rejection_margins``) as its Null margins when it has one."""
    settings = DecisionSettings(rule=rule)
    calibrated = info.get("rejection_margins")
    if rule != "evidence" or not calibrated or has_null:
        return settings
    return replace(settings, null_margins=tuple(float(calibrated[c]) for c in classes))


def recalibrate(
    recognizer: Recognizer,
    sessions: Sequence[Session],
    manifest: Manifest,
    settings: DecisionSettings | None = None,
    targets: Targets | None = None,
) -> OperatingPoints:
    """Operating points of ``recognizer`` chosen on ``sessions``, starting from (and falling
    back to) the margins the loop uses today."""
    settings = settings or DecisionSettings()
    return recalibrate_rules(recognizer, sessions, manifest, {"": settings}, targets)[""]


def recalibrate_rules(
    recognizer: Recognizer,
    sessions: Sequence[Session],
    manifest: Manifest,
    settings: Mapping[str, DecisionSettings],
    targets: Targets | None = None,
) -> dict[str, OperatingPoints]:
    """``recalibrate`` for each of several settings (one per rule), each session's hops
    scored once for every settings that shares a hop."""
    if not sessions:
        raise ValueError("operating points need at least one validation session")
    hops: dict[float, list[HopScores]] = {}
    for one in settings.values():
        if one.hop_s not in hops:
            hops[one.hop_s] = [hop_scores(recognizer, s, manifest, one.hop_s) for s in sessions]
    return {
        name: select_operating_points(
            hops[one.hop_s], recognizer.classes, one, targets, current_margins(recognizer, one)
        )
        for name, one in settings.items()
    }
