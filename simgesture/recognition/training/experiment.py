"""``simgesture train`` and ``ablate``: cross-validated training and evaluation on a dataset.

Per fold (``folds/<name>/``): a checkpoint (everything needed to run it), ``metrics.json``,
the training history (``history.csv``) with its learning curve and the confusion heatmap of
the test windows (``learning_curve`` and ``confusion``, PNG and SVG). Overall:
``metrics.json`` (macro F1, precision, recall per fold and mean ± std), ``confusion.csv`` and
``predictions.csv`` (one row per test window, Null and sync windows included), and
``predictions_segments.csv`` (one row per labelled gesture segment of the test sessions that
has windows, decided by vote and by accumulated evidence; see ``segments``).

``config`` picks the recogniser: a ``ModelConfig`` trains the deep model (``fit.fit``), a
``BaselineConfig`` the linear baseline (``baseline_fit.fit_baseline``); folds, inputs and
outputs are the same. A fold's steps are in ``fold``, its sessions in ``folds``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.jsonio import write_json
from simgesture.recognition.data.segments import SEGMENT_KEYS
from simgesture.recognition.data.windows import check_memory, window_bytes
from simgesture.recognition.model.device_subsets import INFO_KEY as SUBSETS_KEY
from simgesture.recognition.model.device_subsets import subset_info
from simgesture.recognition.training import run_tables
from simgesture.recognition.training.enrolment_eval import evaluate_enrolment, write_enrolment
from simgesture.recognition.training.fold import (
    Fitted,
    FoldData,
    OperatingPointsChosen,
    Progress,
    Tested,
    choose_operating_points,
    fit_fold,
    fold_data,
    test_fold,
)
from simgesture.recognition.training.folds import (
    dataset_windows,
    fold_provenance,
    participants_of,
    planned_folds,
    resolve_modalities,
)
from simgesture.recognition.training.spec import ExperimentSpec, summary_header
from simgesture.streams.types import Dataset


def run_experiment(
    dataset: Dataset, spec: ExperimentSpec, out: str | Path, progress: Progress | None = None
) -> dict[str, Any]:
    """Train and test every fold; write the outputs under ``out``; return the summary."""
    out = Path(out)
    dataset, folds = planned_folds(dataset, spec)
    manifest = dataset.manifest
    stream_ids = resolve_modalities(manifest, spec.modalities)
    check_memory(
        window_bytes(list(dataset.sessions), stream_ids, spec.window),
        f"windows of {spec.window.length_s:g} s every {spec.window.step_s:g} s (--window, --step)",
    )
    windows = dataset_windows(dataset, stream_ids, spec.window)
    sessions = {s.key: s for s in dataset.sessions}
    classes = list(manifest.classes)
    labels = [*classes, manifest.null_label or "Null"]
    results, predictions, segments, enrolment_rows = [], [], [], []
    confusion = np.zeros((len(classes),) * 2, np.int64)
    for index, fold in enumerate(folds, start=1):
        data = fold_data(
            fold, index, len(folds), sessions, windows, stream_ids, classes, spec.window
        )
        fitted = fit_fold(data, spec, progress)
        chosen = choose_operating_points(fitted.recognizer, data, manifest)
        tested = test_fold(fitted, data)
        fold_dir = out / "folds" / fold.name
        _save_checkpoint(fitted, chosen, data, dataset, spec, fold_dir)
        metrics = {
            **tested.metrics,
            "fold": fold.name,
            **fitted.trained,
            **chosen.info(),
            "train_sessions": list(fold.train),
            "validation_sessions": list(fold.validation),
            "test_sessions": list(fold.test),
        }
        if spec.enrol_trials:
            tested_people = sorted({s.participant for s in data.test_sessions})
            mine = evaluate_enrolment(fitted.recognizer, dataset, tested_people, spec.enrol_trials)
            metrics["enrolment"] = write_enrolment(fold_dir, mine, spec.enrol_trials)
            enrolment_rows.extend(mine)
        write_json(fold_dir / "metrics.json", metrics)
        _fold_figures(fold_dir, fitted, tested, data)
        results.append(metrics)
        confusion += tested.confusion
        predictions.extend(
            run_tables.prediction_rows(data.test, tested.scores, tested.predicted, labels)
        )
        segments.extend(run_tables.segment_rows(tested.segments, tested.decisions, classes))
    summary = _summary(results, spec, stream_ids)
    if enrolment_rows:
        summary["enrolment"] = write_enrolment(out, enrolment_rows, spec.enrol_trials)
    write_json(out / "metrics.json", summary)
    run_tables.write_run_tables(out, classes, confusion, predictions, segments)
    return summary


def _save_checkpoint(
    fitted: Fitted,
    chosen: OperatingPointsChosen,
    data: FoldData,
    dataset: Dataset,
    spec: ExperimentSpec,
    fold_dir: Path,
) -> None:
    """The fold's checkpoint, with what it is, its operating points, what it was made from
    and which device subsets it can decide from (measured on the validation windows)."""
    recognizer = fitted.recognizer
    recognizer.info = {
        "split": spec.split if not spec.test else "explicit",
        "fold": data.fold.name,
        "config": spec.config_name if recognizer.kind != "baseline" else "baseline",
        **fitted.outcome,
        **chosen.info(),
        "provenance": fold_provenance(dataset, data.fold, spec),
        SUBSETS_KEY: subset_info(
            recognizer,
            data.validation,
            data.classes,
            "validation: " + ",".join(participants_of(data.fold.validation)),
        ),
    }
    recognizer.save(fold_dir / "checkpoint.pt")


def _fold_figures(fold_dir: Path, fitted: Fitted, tested: Tested, data: FoldData) -> None:
    kind = "baseline" if fitted.recognizer.kind == "baseline" else "deep model"
    where = f"fold {data.fold.name}: train {','.join(participants_of(data.fold.train))}"
    run_tables.write_history(fold_dir, fitted.history)
    run_tables.learning_curve(fold_dir, fitted.history, f"{kind}, {where}")
    run_tables.confusion_figure(
        fold_dir,
        tested.confusion,
        data.classes,
        f"Confusion of the test gesture windows, {kind}\n"
        f"fold {data.fold.name}: test {','.join(participants_of(data.fold.test))}",
    )


def finished_run(dataset: Dataset, spec: ExperimentSpec, out: str | Path) -> dict[str, Any] | None:
    """The summary in ``out/metrics.json`` when that run is the one ``spec`` describes on
    ``dataset`` (same settings, streams and folds, every fold done); None otherwise."""
    path = Path(out) / "metrics.json"
    if not path.is_file():
        return None
    try:
        summary = json.loads(path.read_text())
    except ValueError:
        return None
    dataset, folds = planned_folds(dataset, spec)
    stream_ids = resolve_modalities(dataset.manifest, spec.modalities)
    header = json.loads(json.dumps(summary_header(spec, stream_ids)))  # as JSON has it
    planned = [[f.name, list(f.train), list(f.validation), list(f.test)] for f in folds]
    done = [
        [
            r.get("fold"),
            r.get("train_sessions"),
            r.get("validation_sessions"),
            r.get("test_sessions"),
        ]
        for r in summary.get("folds", [])
    ]
    same = all(summary.get(key) == value for key, value in header.items())
    return summary if same and done == planned else None


def _summary(
    results: list[dict[str, Any]], spec: ExperimentSpec, stream_ids: list[str]
) -> dict[str, Any]:
    summary: dict[str, Any] = {**summary_header(spec, stream_ids), "folds": results}
    for key in (
        "macro_f1",
        "macro_precision",
        "macro_recall",
        "accuracy",
        "null_rejection_auroc",
        *SEGMENT_KEYS,
    ):
        values = np.array([r[key] for r in results], dtype=float)
        summary[key] = {"mean": _nan_stat(np.nanmean, values), "std": _nan_stat(np.nanstd, values)}
    summary["segments"] = int(sum(r["segments"] for r in results))
    return summary


def _nan_stat(stat: Callable[[np.ndarray], float], values: np.ndarray) -> float:
    """``stat`` over the finite values; NaN (without numpy's warning) when there are none."""
    return float(stat(values)) if np.isfinite(values).any() else float("nan")
