"""What a run writes besides its metrics: one row per test window and per test segment, the
run's confusion matrix, and per fold the training history with its learning curve and the
confusion heatmap (PNG and SVG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from simgesture.atomic import save_figure, write_csv
from simgesture.figures.heatmap import heatmap_png
from simgesture.recognition.data.segments import SegmentDecisions, SegmentTable
from simgesture.recognition.data.windows import Windows
from simgesture.recognition.training.baseline_fit import PenaltyReport
from simgesture.recognition.training.fit import EpochReport

PREDICTION_COLUMNS = (
    "participant",
    "session",
    "window_start",
    "window_end",
    "true_label",
    "predicted_label",
    "fused_score",
)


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


def segment_rows(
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


def prediction_rows(
    test: Windows, scores: np.ndarray, predicted: np.ndarray, labels: list[str]
) -> list[list[str]]:
    """One row per test window (Null and sync windows too): who, when, true and predicted
    label, the predicted class's fused score. ``labels`` are the classes, then Null."""
    return [
        [
            test.participants[i],
            test.sessions[i],
            f"{test.starts[i]:.3f}",
            f"{test.starts[i] + test.length_s:.3f}",
            labels[test.labels[i]],
            labels[predicted[i]],
            f"{scores[i, predicted[i]]:.4f}",
        ]
        for i in range(len(test))
    ]


def write_run_tables(
    out: Path,
    classes: list[str],
    confusion: np.ndarray,
    predictions: list[list[str]],
    segments: list[list[str]],
) -> None:
    """``confusion.csv``, ``predictions.csv`` and ``predictions_segments.csv`` of the run."""
    write_csv(
        out / "confusion.csv",
        [["true \\ predicted", *classes]]
        + [[c, *map(str, row)] for c, row in zip(classes, confusion, strict=True)],
    )
    write_csv(out / "predictions.csv", [list(PREDICTION_COLUMNS), *predictions])
    write_csv(out / "predictions_segments.csv", [list(SEGMENT_COLUMNS), *segments])


HISTORY_FILE = "history.csv"
LEARNING_CURVE = "learning_curve"  # .png and .svg
CONFUSION_FIGURE = "confusion"  # .png and .svg


def write_history(fold_dir: Path, history: list[EpochReport] | list[PenaltyReport]) -> Path:
    """The fold's training history, a row per epoch (deep model) or per penalty tried
    (baseline), as ``history.csv``."""
    if history and isinstance(history[0], PenaltyReport):
        header = ["step", "penalty", "validation_f1", "validation_loss", "best_f1", "converged"]
        rows = [
            [
                r.index,
                f"{r.penalty:g}",
                f"{r.validation_f1:.4f}",
                f"{r.validation_loss:.4f}",
                f"{r.best_f1:.4f}",
                str(r.converged).lower(),
            ]
            for r in history
        ]
    else:
        header = ["epoch", "loss", "validation_f1", "best_f1", "best_epoch", "seconds"]
        rows = [
            [
                r.epoch,
                f"{r.loss:.4f}",
                f"{r.validation_f1:.4f}",
                f"{r.best_f1:.4f}",
                r.best_epoch,
                f"{r.seconds:.2f}",
            ]
            for r in history
        ]
    path = fold_dir / HISTORY_FILE
    write_csv(path, [header, *[[str(v) for v in row] for row in rows]])
    return path


def learning_curve(
    fold_dir: Path, history: list[EpochReport] | list[PenaltyReport], title: str
) -> list[Path]:
    """Training loss and validation macro F1 against epoch (deep model; the kept epoch
    marked), or validation loss and F1 against the penalty C (baseline), as PNG and SVG."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt
    from matplotlib.ticker import MaxNLocator

    baseline = bool(history) and isinstance(history[0], PenaltyReport)
    figure, loss_axis = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    f1_axis = loss_axis.twinx()
    if baseline:
        x = [r.penalty for r in history]
        loss_axis.set_xscale("log")
        loss_axis.set_xlabel("penalty C (inverse L2 strength)")
        loss = [r.validation_loss for r in history]
        loss_axis.set_ylabel("validation loss")
        kept = history[-1].best_penalty
    else:
        x = [r.epoch for r in history]
        loss_axis.set_xlabel("epoch")
        loss_axis.xaxis.set_major_locator(MaxNLocator(integer=True))
        loss = [r.loss for r in history]
        loss_axis.set_ylabel("training loss")
        kept = history[-1].best_epoch if history else None
    loss_axis.plot(x, loss, color="tab:blue", marker=".", label=loss_axis.get_ylabel())
    f1_axis.plot(
        x, [r.validation_f1 for r in history], color="tab:orange", marker=".", label="val F1"
    )
    f1_axis.set_ylabel("validation macro F1")
    f1_axis.set_ylim(0.0, 1.02)
    if kept is not None:
        loss_axis.axvline(kept, color="grey", linestyle=":", label="kept")
    handles = [*loss_axis.get_legend_handles_labels()[0], *f1_axis.get_legend_handles_labels()[0]]
    loss_axis.legend(handles=handles, loc="center right", fontsize="small")
    loss_axis.set_title(title, fontsize="medium")
    paths = [
        save_figure(figure, fold_dir / f"{LEARNING_CURVE}.{suffix}", dpi=120)
        for suffix in ("png", "svg")
    ]
    plt.close(figure)
    return paths


def confusion_figure(fold_dir: Path, confusion: np.ndarray, classes: list[str], title: str) -> Path:
    """The fold's confusion of gesture windows, each row as fractions of its true class's
    windows (their count right of the row), as PNG and SVG."""
    counts = confusion.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        fractions = np.where(counts[:, None] > 0, confusion / counts[:, None], np.nan)
    return heatmap_png(
        fractions,
        classes,
        classes,
        title,
        fold_dir / f"{CONFUSION_FIGURE}.png",
        limits=(0.0, 1.0),
        value_label="share of the true class's windows",
        row_notes=[str(int(n)) for n in counts],
        notes_header="windows",
        row_title="true class",
        column_title="predicted class",
    )
