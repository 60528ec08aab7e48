"""``simgesture train`` and ``ablate``: cross-validated training and evaluation on a dataset.

Per fold: a checkpoint (everything needed to run it) and metrics; overall: ``metrics.json``
(macro F1, precision, recall per fold and mean ± std), ``confusion.csv`` and
``predictions.csv`` (one row per test window, Null and sync windows included), and
``predictions_segments.csv`` (one row per labelled gesture segment of the test sessions that
has windows, decided by vote and by accumulated evidence; see ``segments``).

``config`` picks the recogniser: a ``ModelConfig`` trains the deep model (``training.fit``), a
``BaselineConfig`` the linear baseline (``baseline_training.fit_baseline``); folds, inputs and
outputs are the same.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from simgesture.atomic import write_csv
from simgesture.jsonio import write_json
from simgesture.provenance import code_version, command
from simgesture.recognition.baseline_training import PenaltyReport, fit_baseline
from simgesture.recognition.calibration import rejection_margins
from simgesture.recognition.checkpoint import Recognizer
from simgesture.recognition.config import AnyConfig, BaselineConfig, ModelConfig
from simgesture.recognition.decision import RULES, gesture_evidence
from simgesture.recognition.device_subsets import INFO_KEY as SUBSETS_KEY
from simgesture.recognition.device_subsets import subset_info
from simgesture.recognition.enrolment_eval import evaluate_enrolment, write_enrolment
from simgesture.recognition.metrics import confusion_matrix, macro_scores, rejection_auroc
from simgesture.recognition.normalisation import Standardiser
from simgesture.recognition.operating_points import (
    calibration_settings,
    points_key,
    recalibrate,
)
from simgesture.recognition.segments import (
    SEGMENT_KEYS,
    SegmentDecisions,
    SegmentTable,
    decide,
    segment_metrics,
    session_segments,
    window_and_trial_figures,
    window_segments,
)
from simgesture.recognition.splits import Fold, explicit_fold, lopo_folds, loso_folds
from simgesture.recognition.training import EpochReport, TrainSettings, fit
from simgesture.recognition.windows import (
    GESTURE,
    Windows,
    WindowSettings,
    check_memory,
    session_windows,
    window_bytes,
)
from simgesture.streams.types import Dataset, Manifest, Session, modality_of


def resolve_modalities(manifest: Manifest, spec: str | None) -> list[str]:
    """Stream ids from ``watch_left.acc,gyro`` style specs: a stream id, or a sensor kind
    (``acc`` = every device's acc). None means every stream of the manifest."""
    available = list(manifest.stream_ids)
    if not spec:
        return available
    chosen: list[str] = []
    for item in (part.strip() for part in spec.split(",")):
        if not item:
            continue
        matches = [s for s in available if s == item or modality_of(s) == item]
        if not matches:
            raise ValueError(
                f"--modalities: {item!r} is neither a stream id nor a sensor kind "
                f"of this dataset (streams: {', '.join(available)})"
            )
        chosen.extend(m for m in matches if m not in chosen)
    return [s for s in available if s in chosen]  # manifest order


def make_folds(
    keys: list[str], split: str, test: list[str] | None, validation_participants: int = 1
) -> list[Fold]:
    if test:
        return explicit_fold(keys, test, validation_participants)
    if split == "loso":
        return loso_folds(keys)
    if split == "lopo":
        return lopo_folds(keys)
    raise ValueError(f"--split must be loso or lopo (or give --test), got {split!r}")


def select_folds(folds: list[Fold], names: list[str] | None) -> list[Fold]:
    """The folds named (all for None or none named), in split order; a name that is no
    fold's is an error listing the folds there are."""
    if not names:
        return folds
    unknown = [n for n in names if n not in {f.name for f in folds}]
    if unknown:
        raise ValueError(
            f"--folds: no fold {', '.join(map(repr, unknown))}; the folds are "
            f"{', '.join(f.name for f in folds)}"
        )
    return [f for f in folds if f.name in names]


@dataclass
class ExperimentSpec:
    split: str = "lopo"
    test: list[str] | None = None
    config: AnyConfig = field(default_factory=ModelConfig)
    config_name: str = "compact"
    modalities: str | None = None
    window: WindowSettings = field(default_factory=WindowSettings)
    train: TrainSettings = field(default_factory=TrainSettings)
    folds: list[str] | None = None  # run only these folds (by name)
    participants: list[str] | None = None  # use only these participants' sessions
    validation_participants: int = 1  # with ``test``: how many others validate
    enrol_trials: int = 0  # > 0: per test person, with and without enrolment on K trials
    floor: str = "off"  # "choose", "auto" (choose on small data) or "off": see chooses_floor


def select_participants(dataset: Dataset, participants: list[str] | None) -> Dataset:
    """The dataset restricted to ``participants`` (all of it for None)."""
    if not participants:
        return dataset
    have = sorted({s.participant for s in dataset.sessions})
    unknown = sorted(set(participants) - set(have))
    if unknown:
        raise ValueError(
            f"--participants: {', '.join(unknown)} not in the dataset (have {', '.join(have)})"
        )
    chosen = tuple(s for s in dataset.sessions if s.participant in participants)
    return dataclasses.replace(dataset, sessions=chosen)


def with_skipped(problem: str, dataset: Dataset) -> str:
    """``problem``, and the sessions the reader left out, which may be its cause."""
    if not dataset.skipped:
        return problem
    shown = "; ".join(dataset.skipped[:3]) + ("; ..." if len(dataset.skipped) > 3 else "")
    return (
        f"{problem} ({len(dataset.skipped)} session(s) were left out by --skip-bad-sessions: "
        f"{shown})"
    )


class ProgressLine:
    """A progress bar per fold, on stderr: epoch, loss, validation F1, time left; for the
    baseline, one line per penalty tried."""

    def __init__(self, fold: str, index: int, total: int, epochs: int) -> None:
        self.prefix, self.epochs = f"fold {index}/{total} {fold}", epochs
        self.started = time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, r: EpochReport | PenaltyReport) -> None:
        if isinstance(r, PenaltyReport):
            note = "" if r.converged else " (not converged)"
            print(
                f"{self.prefix} C {r.index}/{r.total} = {r.penalty:g}: val F1 "
                f"{r.validation_f1:.3f} loss {r.validation_loss:.3f} best {r.best_f1:.3f}"
                f"@C={r.best_penalty:g} {r.seconds:.1f} s{note}",
                file=sys.stderr,
                flush=True,
            )
            return
        done = r.epoch / self.epochs
        bar = "#" * int(20 * done) + "-" * (20 - int(20 * done))
        eta = (time.perf_counter() - self.started) / r.epoch * (self.epochs - r.epoch)
        line = (
            f"{self.prefix} [{bar}] epoch {r.epoch}/{self.epochs} loss {r.loss:.3f} "
            f"val F1 {r.validation_f1:.3f} best {r.best_f1:.3f}@{r.best_epoch} "
            f"<= {eta:.0f} s left"
        )
        print(
            ("\r" if self.tty else "") + line,
            end="" if self.tty else "\n",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        if self.tty:
            print(file=sys.stderr)


def fold_provenance(dataset: Dataset, fold: Fold, spec: ExperimentSpec) -> dict[str, Any]:
    """What a fold's checkpoint was made from: who trained, validated and tested it, the data
    and how it was made, the command, the seed and the code."""

    def people(keys: Sequence[str]) -> list[str]:
        return sorted({key.split("/")[0] for key in keys})

    return {
        "participants": {
            "train": people(fold.train),
            "validation": people(fold.validation),
            "test": people(fold.test),
        },
        "sessions": {
            "train": list(fold.train),
            "validation": list(fold.validation),
            "test": list(fold.test),
        },
        "data": {
            "path": dataset.root,
            "name": dataset.manifest.name,
            **dict(dataset.manifest.provenance),
        },
        "command": command(),
        "seed": spec.train.seed,
        "code": {**code_version(), "torch": str(torch.__version__)},
    }


def dataset_windows(
    dataset: Dataset, stream_ids: list[str], window: WindowSettings
) -> dict[str, Windows]:
    return {
        s.key: session_windows(s, dataset.manifest, stream_ids, window) for s in dataset.sessions
    }


def run_experiment(
    dataset: Dataset,
    spec: ExperimentSpec,
    out: str | Path,
    progress: Callable[[str, int, int, int], Callable[[EpochReport], None]] | None = None,
) -> dict[str, Any]:
    """Train and test every fold; write the outputs under ``out``; return the summary."""
    out = Path(out)
    try:
        dataset = select_participants(dataset, spec.participants)
        sessions = {s.key: s for s in dataset.sessions}
        folds = select_folds(
            make_folds(sorted(sessions), spec.split, spec.test, spec.validation_participants),
            spec.folds,
        )
    except ValueError as error:
        raise ValueError(with_skipped(str(error), dataset)) from None
    manifest = dataset.manifest
    stream_ids = resolve_modalities(manifest, spec.modalities)
    check_memory(
        window_bytes(list(dataset.sessions), stream_ids, spec.window),
        f"windows of {spec.window.length_s:g} s every {spec.window.step_s:g} s (--window, --step)",
    )
    windows = dataset_windows(dataset, stream_ids, spec.window)
    classes = list(manifest.classes)
    first = dataset.sessions[0]
    channels = [first.streams[s].values.shape[1] for s in stream_ids]
    rates = [first.streams[s].rate_hz for s in stream_ids]
    results, confusion, rows = [], np.zeros((len(classes),) * 2, np.int64), []
    segment_rows: list[list[str]] = []
    enrolment_rows: list[dict[str, Any]] = []
    for index, fold in enumerate(folds, start=1):
        standardiser = Standardiser.fit([sessions[k] for k in fold.train], stream_ids)
        train_on = Windows.concatenate([windows[k] for k in fold.train])
        validation = Windows.concatenate([windows[k] for k in fold.validation])
        validation_sessions = [sessions[k] for k in fold.validation]
        made = (stream_ids, channels, rates, classes, standardiser, spec.window)
        recognizer, outcome, trained = _fit_one(
            spec.config, made, train_on, validation, spec, progress, (fold.name, index, len(folds))
        )
        candidates: dict[str, Recognizer] = {}
        if chooses_floor(spec, len({sessions[k].participant for k in fold.train})):
            floor = _fit_one(BaselineConfig(), made, train_on, validation, spec, None, None)
            candidates = {"deep": recognizer, "baseline": floor[0]}
            figures = {
                kind: validation_evidence_accuracy(r, validation, validation_sessions, classes)
                for kind, r in candidates.items()
            }
            # a tie goes to the floor: when validation cannot tell them apart, the simpler
            # model is the safer choice (on HAPT, 5 people: a tie kept the deep, 4 points worse)
            kept = "baseline" if figures["baseline"] >= figures["deep"] else "deep"
            if kept == "baseline":
                recognizer, outcome, trained = floor
            trained = {**trained, "chosen": kept, "validation_evidence_accuracy": figures}
            outcome = {**outcome, "chosen": kept, "validation_evidence_accuracy": figures}
        margins = rejection_margins(recognizer, validation)
        recognizer.info = {"rejection_margins": margins}  # where the search starts
        points = {
            rule: recalibrate(
                recognizer,
                validation_sessions,
                manifest,
                calibration_settings(recognizer.info, classes, rule, recognizer.has_null),
            ).to_info()
            for rule in RULES
        }
        test = Windows.concatenate([windows[k] for k in fold.test])
        output = recognizer.classify(test.inputs)
        scores = output.scores.numpy()
        predicted = scores.argmax(axis=1)
        gesture = test.kinds == GESTURE
        metrics = macro_scores(test.labels[gesture], predicted[gesture], len(classes))
        top = gesture_evidence(scores, None if output.null is None else output.null.numpy())
        metrics["null_rejection_auroc"] = rejection_auroc(top[gesture], top[~gesture])
        table = session_segments([sessions[k] for k in fold.test], classes)
        decisions = decide(scores, window_segments(test, table))
        metrics.update(segment_metrics(table, decisions, len(classes)))
        if candidates:  # both, on the test trials: what choosing on validation gained
            metrics["floor"] = {}
            for kind, candidate in candidates.items():
                mine = scores if candidate is recognizer else None
                mine = candidate.classify(test.inputs).scores.numpy() if mine is None else mine
                f1, accuracy, _ = window_and_trial_figures(mine, test, table, len(classes))
                metrics["floor"][kind] = {"macro_f1": f1, "segment_evidence_accuracy": accuracy}
        metrics.update(
            fold=fold.name,
            **trained,
            rejection_margins=margins,
            **{points_key(rule): info for rule, info in points.items()},
            train_sessions=list(fold.train),
            validation_sessions=list(fold.validation),
            test_sessions=list(fold.test),
        )
        confusion += confusion_matrix(test.labels[gesture], predicted[gesture], len(classes))
        fold_dir = out / "folds" / fold.name
        split = spec.split if not spec.test else "explicit"
        recognizer.info = {
            "split": split,
            "fold": fold.name,
            "config": spec.config_name if recognizer.kind != "baseline" else "baseline",
            **outcome,
            "rejection_margins": margins,
            **{points_key(rule): info for rule, info in points.items()},
            "provenance": fold_provenance(dataset, fold, spec),
            SUBSETS_KEY: subset_info(
                recognizer,
                validation,
                classes,
                "validation: " + ",".join(sorted({s.participant for s in validation_sessions})),
            ),
        }
        recognizer.save(fold_dir / "checkpoint.pt")
        if spec.enrol_trials:
            people = sorted({sessions[k].participant for k in fold.test})
            mine = evaluate_enrolment(recognizer, dataset, people, spec.enrol_trials)
            metrics["enrolment"] = write_enrolment(fold_dir, mine, spec.enrol_trials)
            enrolment_rows.extend(mine)
        write_json(fold_dir / "metrics.json", metrics)
        results.append(metrics)
        labels = [*classes, manifest.null_label or "Null"]
        for i in range(len(test)):
            rows.append(
                [
                    test.participants[i],
                    test.sessions[i],
                    f"{test.starts[i]:.3f}",
                    f"{test.starts[i] + test.length_s:.3f}",
                    labels[test.labels[i]],
                    classes[predicted[i]],
                    f"{scores[i, predicted[i]]:.4f}",
                ]
            )
        segment_rows.extend(_segment_rows(table, decisions, classes))
    summary = _summary(results, spec, stream_ids)
    if enrolment_rows:
        summary["enrolment"] = write_enrolment(out, enrolment_rows, spec.enrol_trials)
    write_json(out / "metrics.json", summary)
    write_csv(
        out / "confusion.csv",
        [["true \\ predicted", *classes]]
        + [[c, *map(str, row)] for c, row in zip(classes, confusion, strict=True)],
    )
    write_csv(
        out / "predictions.csv",
        [
            [
                "participant",
                "session",
                "window_start",
                "window_end",
                "true_label",
                "predicted_label",
                "fused_score",
            ],
            *rows,
        ],
    )
    write_csv(out / "predictions_segments.csv", [list(SEGMENT_COLUMNS), *segment_rows])
    return summary


SEGMENT_COLUMNS = (
    "participant",
    "session",
    "segment_start",
    "segment_end",
    "true_label",
    "vote_label",
    "evidence_label",
    "evidence_margin",
    "windows",
)


def _segment_rows(
    table: SegmentTable, decisions: SegmentDecisions, classes: list[str]
) -> list[list[str]]:
    rows = []
    for j, s in enumerate(decisions.segments):
        participant, session = str(table.keys[s]).split("/", 1)
        rows.append(
            [
                participant,
                session,
                f"{table.starts[s]:.3f}",
                f"{table.ends[s]:.3f}",
                classes[table.labels[s]],
                classes[decisions.vote[j]],
                classes[decisions.evidence[j]],
                f"{decisions.margin[j]:.4f}",
                str(decisions.windows[j]),
            ]
        )
    return rows


SMALL_DATA_PEOPLE = 5  # training participants at or below which ``floor="auto"`` chooses


def chooses_floor(spec: ExperimentSpec, training_people: int) -> bool:
    """Whether a fold also fits the baseline and keeps whichever decides the validation
    trials better (the baseline on a tie): ``floor`` "choose", or "auto" on small data (at most
    ``SMALL_DATA_PEOPLE`` training participants); never when the baseline is what is trained."""
    if isinstance(spec.config, BaselineConfig) or spec.floor == "off":
        return False
    return spec.floor == "choose" or training_people <= SMALL_DATA_PEOPLE


def validation_evidence_accuracy(
    recognizer: Recognizer, validation: Windows, sessions: list[Session], classes: list[str]
) -> float:
    """Per-trial accuracy of accumulated evidence over the validation sessions' gestures (0
    when none is decided)."""
    table = session_segments(sessions, classes)
    scores = recognizer.classify(validation.inputs).scores.numpy()
    _, accuracy, decided = window_and_trial_figures(scores, validation, table, len(classes))
    return accuracy if decided else 0.0


def _fit_one(config, made, train_on, validation, spec, progress, where):
    """A recogniser of ``config`` fitted on the fold: (recognizer, outcome, trained), the
    latter two the figures its checkpoint and metrics record."""
    stream_ids, channels, rates, classes, standardiser, window = made
    torch.manual_seed(spec.train.seed)
    recognizer = Recognizer.create(
        stream_ids, channels, rates, classes, config, standardiser, window
    )
    baseline = isinstance(config, BaselineConfig)
    steps = len(config.penalties) if baseline else spec.train.max_epochs
    reporter = progress(*where, steps) if progress and where else None
    if baseline:
        tried = fit_baseline(recognizer, train_on, validation, spec.train, reporter)
        outcome = {"penalty": tried[-1].best_penalty, "validation_f1": tried[-1].best_f1}
        trained = {"penalty": outcome["penalty"], "penalties_tried": len(tried)}
    else:
        history = fit(recognizer, train_on, validation, spec.train, reporter)
        outcome = {"best_epoch": history[-1].best_epoch, "validation_f1": history[-1].best_f1}
        trained = {"best_epoch": history[-1].best_epoch, "epochs_run": len(history)}
    if reporter is not None and hasattr(reporter, "close"):
        reporter.close()
    return recognizer, outcome, trained


def summary_header(spec: ExperimentSpec, stream_ids: list[str]) -> dict[str, Any]:
    """What a run was: split, recogniser, streams, windows and training settings."""
    return {
        "split": spec.split if not spec.test else "explicit",
        "config": spec.config_name,
        "fusion": spec.config.fusion,
        "null_class": bool(getattr(spec.config, "null_class", False)),
        "modalities": stream_ids,
        "window": {
            "length_s": spec.window.length_s,
            "step_s": spec.window.step_s,
            "threshold": spec.window.threshold,
        },
        "train": run_settings(spec),
    }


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
    dataset = select_participants(dataset, spec.participants)
    stream_ids = resolve_modalities(dataset.manifest, spec.modalities)
    folds = select_folds(
        make_folds(
            sorted(s.key for s in dataset.sessions),
            spec.split,
            spec.test,
            spec.validation_participants,
        ),
        spec.folds,
    )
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


def run_settings(spec: ExperimentSpec) -> dict[str, Any]:
    """The training settings a run's results depend on (the device is not one of them)."""
    settings = dataclasses.asdict(spec.train)
    settings.pop("device")
    settings["betas"] = list(settings["betas"])
    return settings


def _nan_stat(stat: Callable[[np.ndarray], float], values: np.ndarray) -> float:
    """``stat`` over the finite values; NaN (without numpy's warning) when there are none."""
    return float(stat(values)) if np.isfinite(values).any() else float("nan")
