"""Classification metrics, computed on gesture windows."""

from __future__ import annotations

import numpy as np


def confusion_matrix(true: np.ndarray, predicted: np.ndarray, classes: int) -> np.ndarray:
    matrix = np.zeros((classes, classes), dtype=np.int64)
    np.add.at(matrix, (true, predicted), 1)
    return matrix


def per_class(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Precision, recall and F1 per class (0 where undefined)."""
    tp = np.diag(matrix).astype(float)
    predicted, actual = matrix.sum(axis=0), matrix.sum(axis=1)
    precision = np.divide(tp, predicted, out=np.zeros_like(tp), where=predicted > 0)
    recall = np.divide(tp, actual, out=np.zeros_like(tp), where=actual > 0)
    total = precision + recall
    f1 = np.divide(2 * precision * recall, total, out=np.zeros_like(tp), where=total > 0)
    return precision, recall, f1


def macro_scores(true: np.ndarray, predicted: np.ndarray, classes: int) -> dict[str, float]:
    """Macro precision, recall and F1 over the classes present in ``true``."""
    matrix = confusion_matrix(true, predicted, classes)
    precision, recall, f1 = per_class(matrix)
    present = matrix.sum(axis=1) > 0
    if not present.any():
        return {"macro_f1": 0.0, "macro_precision": 0.0, "macro_recall": 0.0, "accuracy": 0.0}
    return {
        "macro_f1": float(f1[present].mean()),
        "macro_precision": float(precision[present].mean()),
        "macro_recall": float(recall[present].mean()),
        "accuracy": float(np.trace(matrix) / matrix.sum()),
    }


def rejection_auroc(gesture_scores: np.ndarray, null_scores: np.ndarray) -> float:
    """How well a window's gesture evidence (``gesture_evidence``) separates gesture windows
    from Null ones (AUROC)."""
    if not len(gesture_scores) or not len(null_scores):
        return float("nan")
    values = np.concatenate([gesture_scores, null_scores])
    ranks = np.empty(len(values))
    ranks[np.argsort(values, kind="stable")] = np.arange(1, len(values) + 1)
    positive = ranks[: len(gesture_scores)].sum()
    n_pos, n_neg = len(gesture_scores), len(null_scores)
    return float((positive - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))
