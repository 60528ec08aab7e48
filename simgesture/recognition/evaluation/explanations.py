"""What each modality contributes to a checkpoint's decisions on a dataset (``simgesture
explain CHECKPOINT DATA``).

Every session of the dataset (or the chosen ones) is windowed with the recogniser's own stream
ids and window settings; its gesture windows (Null and sync windows left out) are classified.

LLR fusion: the fused score of class c is the sum over modalities m of ``llr[m, c]``, so
- ``llr_by_class``: per TRUE class c, the mean over its windows of ``llr[m, c]`` (the evidence
  modality m gives for the right class);
- ``llr_by_predicted_class``: per PREDICTED class p, the mean over the windows predicted p of
  ``llr[m, p]`` (the evidence behind each decision, right or wrong);
- ``llr_share``: per window, modality m's signed share of the predicted class's score,
  ``llr[m, p] / sum_m' |llr[m', p]|`` (in [-1, 1]; the |shares| of a window sum to 1, and 0
  where every LLR is 0), averaged per predicted class and over all windows.
Attention fusion (rows: the querying modality, columns: the attended one; rows sum to 1):
- ``attention_mean``: the mean attention map over all windows; ``attention_by_class``: the
  mean map per true class; ``attention_received_by_class``: per true class, the attention each
  modality receives (column means of the class's map, so a row sums to 1).
Both: per-class accuracy (``accuracy_by_class.csv``) and ``explain.json`` with everything.

Files: CSVs with a header ``class,<stream ids>`` (``attention_mean.csv``: ``query \\ key``);
a class without windows has ``nan`` cells. Figures: a heatmap per matrix, as PNG and as SVG
(``simgesture.figures.heatmap``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import write_csv
from simgesture.figures.heatmap import heatmap_png
from simgesture.jsonio import write_json
from simgesture.recognition.data.selection import check_sessions, check_streams
from simgesture.recognition.data.windows import GESTURE, Windows, session_windows
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.streams.types import Dataset

LLR_SHARE_NORMALISATION = "llr[m, pred] / sum_m |llr[m, pred]| per window, then mean"


def gesture_windows(
    recognizer: Recognizer, dataset: Dataset, sessions: Sequence[str] | None = None
) -> tuple[Windows, np.ndarray, int, list[str]]:
    """The gesture windows of the chosen sessions, their true labels as indices into
    ``recognizer.classes``, how many windows were left out because the recogniser does not
    know their class, and the chosen session keys."""
    check_streams(recognizer.stream_ids, dataset.manifest)
    keys = check_sessions([s.key for s in dataset.sessions], sessions)
    if not keys:
        raise ValueError("the dataset has no sessions")
    chosen = [s for s in dataset.sessions if s.key in keys]
    parts = []
    for session in chosen:
        windows = session_windows(
            session, dataset.manifest, recognizer.stream_ids, recognizer.window
        )
        parts.append(windows.select(windows.kinds == GESTURE))
    windows = Windows.concatenate(parts)
    names = list(dataset.manifest.classes)
    index = {c: i for i, c in enumerate(recognizer.classes)}
    labels = np.array([index.get(names[label], -1) for label in windows.labels], np.int64)
    known = labels >= 0
    if not known.any():
        raise ValueError(
            f"no gesture windows of the recogniser's classes in session(s) {', '.join(keys)}"
        )
    return windows.select(known), labels[known], int((~known).sum()), keys


def class_means(
    values: np.ndarray, groups: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``values`` (N, ...) per group id in [0, count) (NaN for an empty group) and
    the group sizes."""
    sizes = np.bincount(groups, minlength=count)
    means = np.full((count, *values.shape[1:]), np.nan)
    for c in np.flatnonzero(sizes):
        means[c] = values[groups == c].mean(axis=0)
    return means, sizes


def llr_explanation(
    llr: np.ndarray, labels: np.ndarray, predicted: np.ndarray, classes: int
) -> dict[str, np.ndarray]:
    """The LLR matrices (see the module docstring) from per-window LLRs (N, M, classes)."""
    n = np.arange(len(labels))
    own = llr[n, :, labels]  # (N, M): each modality's LLR for the true class
    chosen = llr[n, :, predicted]  # (N, M): ... for the predicted class
    total = np.abs(chosen).sum(axis=1, keepdims=True)
    share = np.divide(chosen, total, out=np.zeros_like(chosen), where=total > 0)
    by_class, _ = class_means(own, labels, classes)
    by_predicted, predicted_sizes = class_means(chosen, predicted, classes)
    share_by_predicted, _ = class_means(share, predicted, classes)
    return {
        "by_class": by_class,
        "by_predicted_class": by_predicted,
        "predicted_windows": predicted_sizes,
        "share_by_predicted_class": share_by_predicted,
        "share": share.mean(axis=0),
    }


def attention_explanation(
    attention: np.ndarray, labels: np.ndarray, classes: int
) -> dict[str, np.ndarray]:
    """Mean attention maps (M, M) overall and per true class, and per class the attention
    each modality receives."""
    by_class, _ = class_means(attention, labels, classes)
    return {
        "mean": attention.mean(axis=0),
        "by_class": by_class,
        "received_by_class": by_class.mean(axis=1),
    }


def explain(
    recognizer: Recognizer, dataset: Dataset, out: str | Path, sessions: list[str] | None = None
) -> dict[str, Any]:
    """Classify the gesture windows of ``dataset`` (or of ``sessions``, keys "P01/S1"), write
    the data files and figures under ``out`` and return the summary (``explain.json``)."""
    out = Path(out)
    windows, labels, unknown, keys = gesture_windows(recognizer, dataset, sessions)
    output = recognizer.classify(windows.inputs)
    predicted = output.scores.numpy().argmax(axis=1)
    classes, streams = list(recognizer.classes), list(recognizer.stream_ids)
    k = len(classes)
    correct = predicted == labels
    accuracy, sizes = class_means(correct.astype(float), labels, k)
    summary: dict[str, Any] = {
        "kind": recognizer.kind,
        "fusion": recognizer.config.fusion,
        "checkpoint": recognizer.info,
        "stream_ids": streams,
        "classes": classes,
        "sessions": keys,
        "window": {
            "length_s": recognizer.window.length_s,
            "step_s": recognizer.window.step_s,
            "threshold": recognizer.window.threshold,
        },
        "windows": len(labels),
        "windows_of_unknown_classes": unknown,
        "accuracy": float(correct.mean()),
        "per_class": {
            c: {"windows": int(sizes[i]), "accuracy": _number(accuracy[i])}
            for i, c in enumerate(classes)
        },
    }
    notes = [f"n={sizes[i]}  acc {accuracy[i]:.2f}" if sizes[i] else "n=0" for i in range(k)]
    where = f"{len(labels)} gesture windows from {len(keys)} session(s)"
    files = [
        _write_csv(
            out / "accuracy_by_class.csv",
            ["class", "windows", "correct", "accuracy"],
            [
                [c, int(sizes[i]), int(correct[labels == i].sum()), _cell(accuracy[i])]
                for i, c in enumerate(classes)
            ],
        )
    ]
    if output.llr is not None:
        llr = llr_explanation(output.llr.numpy().astype(float), labels, predicted, k)
        predicted_notes = [f"n={n}" for n in llr["predicted_windows"]]
        files += [
            _matrix_csv(out / "llr_by_class.csv", "class", classes, streams, llr["by_class"]),
            _matrix_csv(
                out / "llr_by_predicted_class.csv",
                "class",
                classes,
                streams,
                llr["by_predicted_class"],
            ),
            _matrix_csv(
                out / "llr_share.csv",
                "class",
                [*classes, "all"],
                streams,
                np.vstack([llr["share_by_predicted_class"], llr["share"]]),
            ),
            heatmap_png(
                llr["by_class"],
                classes,
                streams,
                f"Mean LLR of each modality for the true class\nrows: true class; {where}",
                out / "llr_by_class.png",
                diverging=True,
                value_label="mean LLR (nats)",
                row_notes=notes,
                row_title="true class",
                column_title="modality (stream)",
                notes_header="windows, accuracy",
            ),
            heatmap_png(
                llr["by_predicted_class"],
                classes,
                streams,
                "Mean LLR of each modality for the predicted class\n"
                f"rows: predicted class; {where}",
                out / "llr_by_predicted_class.png",
                diverging=True,
                value_label="mean LLR (nats)",
                row_title="predicted class",
                column_title="modality (stream)",
                row_notes=predicted_notes,
                notes_header="windows",
            ),
            heatmap_png(
                np.vstack([llr["share_by_predicted_class"], llr["share"]]),
                [*classes, "all windows"],
                streams,
                "Signed share of each modality in the predicted class's score\n"
                "llr[m, pred] / sum |llr[., pred]|, mean per predicted class",
                out / "llr_share.png",
                diverging=True,
                limits=(-1.0, 1.0),
                value_label="signed share of |LLR| (no unit)",
                row_title="predicted class (last row: all windows)",
                column_title="modality (stream)",
                row_notes=[*predicted_notes, f"n={len(labels)}"],
                notes_header="windows",
            ),
        ]
        summary["llr"] = {
            "by_class": _rows(classes, streams, llr["by_class"]),
            "by_predicted_class": _rows(classes, streams, llr["by_predicted_class"]),
            "predicted_windows": dict(
                zip(classes, map(int, llr["predicted_windows"]), strict=True)
            ),
            "share": dict(zip(streams, map(_number, llr["share"]), strict=True)),
            "share_by_predicted_class": _rows(classes, streams, llr["share_by_predicted_class"]),
            "share_normalisation": LLR_SHARE_NORMALISATION,
        }
    if output.attention is not None:
        att = attention_explanation(output.attention.numpy().astype(float), labels, k)
        # Uniform attention (1/M) sits mid-scale; stronger focus extends the scale.
        m = len(streams)
        limits = (0.0, max(2.0 / m, float(np.nanmax(att["by_class"]))))
        uniform = (
            f"colour scale 0..{limits[1]:.2f}: uniform attention (1/{m} = {1 / m:.3f}) is mid-scale"
        )
        by_class = {
            c: {
                "windows": int(sizes[i]),
                "attention": None if not sizes[i] else att["by_class"][i].tolist(),
            }
            for i, c in enumerate(classes)
        }
        write_json(
            out / "attention_by_class.json",
            {
                "stream_ids": streams,
                "rows": "query modality",
                "columns": "key modality",
                "classes": by_class,
            },
        )
        files += [
            _matrix_csv(out / "attention_mean.csv", "query \\ key", streams, streams, att["mean"]),
            out / "attention_by_class.json",
            _matrix_csv(
                out / "attention_received_by_class.csv",
                "class",
                classes,
                streams,
                att["received_by_class"],
            ),
            heatmap_png(
                att["mean"],
                streams,
                streams,
                "Mean attention across modalities\n"
                f"rows: query, columns: key (each row sums to 1); {where}\n"
                f"{uniform}",
                out / "attention_mean.png",
                limits=limits,
                value_label="attention weight (no unit)",
                row_title="query modality",
                column_title="key modality",
            ),
            heatmap_png(
                att["received_by_class"],
                classes,
                streams,
                "Attention each modality receives, per true class\n"
                f"mean over queries and windows; {where}\n{uniform}",
                out / "attention_received_by_class.png",
                limits=limits,
                value_label="attention weight (no unit)",
                row_notes=notes,
                row_title="true class",
                column_title="attended modality",
                notes_header="windows, accuracy",
            ),
        ]
        summary["attention"] = {
            "mean": att["mean"].tolist(),
            "received_by_class": _rows(classes, streams, att["received_by_class"]),
        }
    figures = [p.with_suffix(".svg") for p in files if p.suffix == ".png"]
    summary["files"] = sorted([p.name for p in files + figures if p.is_file()] + ["explain.json"])
    write_json(out / "explain.json", summary)
    return summary


def _number(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _cell(value: float) -> str:
    return f"{value:.6g}" if np.isfinite(value) else "nan"


def _rows(
    rows: Sequence[str], columns: Sequence[str], matrix: np.ndarray
) -> dict[str, dict[str, float | None]]:
    return {
        r: {c: _number(v) for c, v in zip(columns, line, strict=True)}
        for r, line in zip(rows, matrix, strict=True)
    }


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> Path:
    return write_csv(path, [header, *rows])


def _matrix_csv(
    path: Path, corner: str, rows: Sequence[str], columns: Sequence[str], matrix: np.ndarray
) -> Path:
    return _write_csv(
        path,
        [corner, *columns],
        [[r, *map(_cell, line)] for r, line in zip(rows, matrix, strict=True)],
    )
