"""One fold's steps: fit the recogniser (and the baseline floor, where chosen), choose its
operating points on the validation sessions, and test it.

Each step takes what the one before made and returns what the next needs; ``run_experiment``
strings them together and writes what they return."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from simgesture.recognition.data.metrics import confusion_matrix, macro_scores, rejection_auroc
from simgesture.recognition.data.normalisation import Standardiser
from simgesture.recognition.data.segments import (
    SegmentDecisions,
    SegmentTable,
    decide,
    segment_metrics,
    session_segments,
    window_and_trial_figures,
    window_segments,
)
from simgesture.recognition.data.splits import Fold
from simgesture.recognition.data.windows import GESTURE, Windows, WindowSettings
from simgesture.recognition.decisions.operating_points import (
    calibration_settings,
    points_key,
    recalibrate_rules,
)
from simgesture.recognition.decisions.rules import RULES, gesture_evidence
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.model.config import AnyConfig, BaselineConfig
from simgesture.recognition.training.baseline_fit import PenaltyReport, fit_baseline
from simgesture.recognition.training.calibration import rejection_margins
from simgesture.recognition.training.fit import EpochReport, fit
from simgesture.recognition.training.folds import participants_of
from simgesture.recognition.training.spec import ExperimentSpec, chooses_floor
from simgesture.streams.types import Manifest, Session

Report = EpochReport | PenaltyReport
Progress = Callable[[str, int, int, int], Callable[[Report], None]]


@dataclass(frozen=True)
class FoldData:
    """A fold's windows and sessions, and what every recogniser of the run is made with."""

    fold: Fold
    index: int  # 1-based, of ``total``
    total: int
    stream_ids: list[str]
    channels: list[int]
    rates: list[float]
    classes: list[str]
    window: WindowSettings
    standardiser: Standardiser
    train: Windows
    validation: Windows
    validation_sessions: list[Session]
    test: Windows
    test_sessions: list[Session]


@dataclass
class Fitted:
    """A fitted recogniser with the figures its checkpoint (``outcome``) and metrics
    (``trained``) record, its training history, and the candidates a floor chose between."""

    recognizer: Recognizer
    outcome: dict[str, Any]
    trained: dict[str, Any]
    history: list[Report]
    candidates: dict[str, Recognizer] = field(default_factory=dict)


def fold_data(
    fold: Fold,
    index: int,
    total: int,
    sessions: dict[str, Session],
    windows: dict[str, Windows],
    stream_ids: list[str],
    classes: list[str],
    window: WindowSettings,
) -> FoldData:
    """The fold's windows, and a standardiser fitted on its training sessions alone."""
    first = sessions[fold.train[0]]
    return FoldData(
        fold=fold,
        index=index,
        total=total,
        stream_ids=stream_ids,
        channels=[first.streams[s].values.shape[1] for s in stream_ids],
        rates=[first.streams[s].rate_hz for s in stream_ids],
        classes=classes,
        window=window,
        standardiser=Standardiser.fit([sessions[k] for k in fold.train], stream_ids),
        train=Windows.concatenate([windows[k] for k in fold.train]),
        validation=Windows.concatenate([windows[k] for k in fold.validation]),
        validation_sessions=[sessions[k] for k in fold.validation],
        test=Windows.concatenate([windows[k] for k in fold.test]),
        test_sessions=[sessions[k] for k in fold.test],
    )


def fit_fold(data: FoldData, spec: ExperimentSpec, progress: Progress | None) -> Fitted:
    """The spec's recogniser fitted on the fold; where the spec chooses a floor, the baseline
    too, and whichever decides the validation trials better is kept (the baseline on a tie:
    when validation cannot tell them apart, the simpler model is the safer choice; on HAPT,
    5 people, a tie that kept the deep model cost 4 points)."""
    fitted = _fit_one(spec.config, data, spec, progress)
    if not chooses_floor(spec, len(participants_of(data.fold.train))):
        return fitted
    floor = _fit_one(BaselineConfig(), data, spec, None)
    candidates = {"deep": fitted.recognizer, "baseline": floor.recognizer}
    figures = {
        kind: validation_evidence_accuracy(
            r, data.validation, data.validation_sessions, data.classes
        )
        for kind, r in candidates.items()
    }
    kept = "baseline" if figures["baseline"] >= figures["deep"] else "deep"
    chosen = floor if kept == "baseline" else fitted
    choice = {"chosen": kept, "validation_evidence_accuracy": figures}
    return Fitted(
        chosen.recognizer,
        {**chosen.outcome, **choice},
        {**chosen.trained, **choice},
        chosen.history,
        candidates,
    )


def validation_evidence_accuracy(
    recognizer: Recognizer, validation: Windows, sessions: list[Session], classes: list[str]
) -> float:
    """Per-trial accuracy of accumulated evidence over the validation sessions' gestures (0
    when none is decided)."""
    table = session_segments(sessions, classes)
    scores = recognizer.classify(validation.inputs).scores.numpy()
    _, accuracy, decided = window_and_trial_figures(scores, validation, table, len(classes))
    return accuracy if decided else 0.0


def _fit_one(
    config: AnyConfig, data: FoldData, spec: ExperimentSpec, progress: Progress | None
) -> Fitted:
    """A recogniser of ``config`` fitted on the fold's training windows, validated on its
    validation windows."""
    torch.manual_seed(spec.train.seed)
    recognizer = Recognizer.create(
        data.stream_ids,
        data.channels,
        data.rates,
        data.classes,
        config,
        data.standardiser,
        data.window,
    )
    baseline = isinstance(config, BaselineConfig)
    steps = len(config.penalties) if baseline else spec.train.max_epochs
    reporter = progress(data.fold.name, data.index, data.total, steps) if progress else None
    history: list[Report]
    if baseline:
        history = fit_baseline(recognizer, data.train, data.validation, spec.train, reporter)
        outcome = {"penalty": history[-1].best_penalty, "validation_f1": history[-1].best_f1}
        trained = {"penalty": outcome["penalty"], "penalties_tried": len(history)}
    else:
        history = fit(recognizer, data.train, data.validation, spec.train, reporter)
        outcome = {"best_epoch": history[-1].best_epoch, "validation_f1": history[-1].best_f1}
        trained = {"best_epoch": history[-1].best_epoch, "epochs_run": len(history)}
    if reporter is not None and hasattr(reporter, "close"):
        reporter.close()
    return Fitted(recognizer, outcome, trained, history)


@dataclass(frozen=True)
class OperatingPointsChosen:
    """The rejection margins the search starts from, and each rule's chosen operating points
    (as ``info[points_key(rule)]`` holds them)."""

    margins: list[float]
    points: dict[str, dict[str, Any]]

    def info(self) -> dict[str, Any]:
        return {
            "rejection_margins": self.margins,
            **{points_key(rule): points for rule, points in self.points.items()},
        }


def choose_operating_points(
    recognizer: Recognizer, data: FoldData, manifest: Manifest
) -> OperatingPointsChosen:
    """Margins from the validation windows, then every rule's operating points replayed on
    the validation sessions (each hop scored once for all rules)."""
    margins = rejection_margins(recognizer, data.validation)
    recognizer.info = {"rejection_margins": margins}  # where the search starts
    settings = {
        rule: calibration_settings(recognizer.info, data.classes, rule, recognizer.has_null)
        for rule in RULES
    }
    chosen = recalibrate_rules(recognizer, data.validation_sessions, manifest, settings)
    return OperatingPointsChosen(margins, {rule: p.to_info() for rule, p in chosen.items()})


@dataclass(frozen=True)
class Tested:
    """A fold's test: figures, window scores and decisions, per-segment decisions."""

    metrics: dict[str, Any]
    scores: np.ndarray  # (windows, classes)
    predicted: np.ndarray  # (windows,)
    confusion: np.ndarray  # (classes, classes), gesture windows
    segments: SegmentTable
    decisions: SegmentDecisions


def test_fold(fitted: Fitted, data: FoldData) -> Tested:
    """The kept recogniser on the fold's test windows: macro scores of the gesture windows,
    Null rejection, per-segment decisions; with a floor, both candidates' figures."""
    test, classes = data.test, data.classes
    output = fitted.recognizer.classify(test.inputs)
    scores = output.scores.numpy()
    predicted = scores.argmax(axis=1)
    gesture = test.kinds == GESTURE
    metrics = macro_scores(test.labels[gesture], predicted[gesture], len(classes))
    top = gesture_evidence(scores, None if output.null is None else output.null.numpy())
    metrics["null_rejection_auroc"] = rejection_auroc(top[gesture], top[~gesture])
    table = session_segments(data.test_sessions, classes)
    decisions = decide(scores, window_segments(test, table))
    metrics.update(segment_metrics(table, decisions, len(classes)))
    if fitted.candidates:  # both, on the test trials: what choosing on validation gained
        metrics["floor"] = {}
        for kind, candidate in fitted.candidates.items():
            mine = scores if candidate is fitted.recognizer else None
            mine = candidate.classify(test.inputs).scores.numpy() if mine is None else mine
            f1, accuracy, _ = window_and_trial_figures(mine, test, table, len(classes))
            metrics["floor"][kind] = {"macro_f1": f1, "segment_evidence_accuracy": accuracy}
    confusion = confusion_matrix(test.labels[gesture], predicted[gesture], len(classes))
    return Tested(metrics, scores, predicted, confusion, table, decisions)
