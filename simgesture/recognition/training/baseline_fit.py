"""Fitting the linear baseline: scikit-learn's multinomial logistic regression (L2) on the
standardised window features, one fit per value of C in the config's grid, the one with the
best validation macro F1 kept (ties: the lower validation log-loss). The grid is walked from
the strongest penalty up, each fit starting from the previous solution: the loss is strictly
convex, so this reaches the same optimum in a fraction of the iterations. Like the deep model it
trains and validates on gesture windows only; Null and sync windows are for rejection.

The fitted coefficients are copied into the ``BaselineClassifier``'s parameters, so running and
saving it needs torch only."""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from threadpoolctl import threadpool_limits

from simgesture.recognition.data.metrics import macro_scores
from simgesture.recognition.data.windows import Windows
from simgesture.recognition.model.baseline import BaselineClassifier
from simgesture.recognition.model.checkpoint import Recognizer
from simgesture.recognition.training.fit import TrainSettings, gesture_only

MIN_FEATURE_SCALE = 1e-4  # inputs are in standard units: a flatter feature is constant
ABSENT_CLASS_GAP = 30.0  # nats below the lowest trained bias for classes training lacks


@dataclass(frozen=True)
class PenaltyReport:
    """One value of C tried: its validation macro F1 and the best so far."""

    index: int  # 1-based, of ``total``
    total: int
    penalty: float  # C, the inverse L2 strength
    validation_f1: float
    validation_loss: float
    best_f1: float
    best_penalty: float
    converged: bool
    seconds: float


def window_feature_matrix(
    recognizer: Recognizer, windows: Windows, batch_size: int = 1024
) -> np.ndarray:
    """(N, F) unstandardised features of raw ``windows``, as the model computes them."""
    model = _baseline(recognizer)
    tensors, _ = recognizer.tensors(windows.inputs)
    with torch.no_grad():
        parts = [
            model.raw_features([t[s : s + batch_size] for t in tensors])
            for s in range(0, len(windows), batch_size)
        ]
    return torch.cat(parts).double().numpy()


def fit_baseline(
    recognizer: Recognizer,
    train: Windows,
    validation: Windows,
    settings: TrainSettings,
    on_penalty: Callable[[PenaltyReport], None] | None = None,
) -> list[PenaltyReport]:
    """Fit ``recognizer``'s baseline in place on gesture windows; returns one report per C."""
    model = _baseline(recognizer)
    train, validation = gesture_only(train), gesture_only(validation)
    if not len(train) or not len(validation):
        raise ValueError("training and validation need gesture windows")
    if len(np.unique(train.labels)) < 2:
        raise ValueError("the baseline needs training windows of at least two classes")
    raw = window_feature_matrix(recognizer, train)
    mean, scale = raw.mean(axis=0), np.maximum(raw.std(axis=0), MIN_FEATURE_SCALE)
    x_train = (raw - mean) / scale
    x_val = (window_feature_matrix(recognizer, validation) - mean) / scale
    classes = len(recognizer.classes)
    best: tuple[float, float] = (-1.0, -np.inf)
    best_coefficients: tuple[np.ndarray, np.ndarray] | None = None
    best_penalty, history = 0.0, []
    penalties = sorted(model.config.penalties)
    # l1_ratio 0 is the L2 penalty; with L-BFGS and several classes the loss is multinomial.
    fitted = LogisticRegression(
        l1_ratio=0.0,
        solver="lbfgs",
        max_iter=model.config.max_iter,
        warm_start=True,
        random_state=settings.seed,
    )
    for index, penalty in enumerate(penalties, start=1):
        started = time.perf_counter()
        # One BLAS thread: L-BFGS's sums then come out the same on any machine.
        with threadpool_limits(limits=1):
            converged = _fit(fitted.set_params(C=penalty), x_train, train.labels)
        coefficients = _full_coefficients(fitted, classes)
        probabilities = _probabilities(coefficients, x_val)
        f1 = macro_scores(validation.labels, probabilities.argmax(axis=1), classes)["macro_f1"]
        loss = float(
            -np.mean(
                np.log(
                    np.maximum(probabilities[np.arange(len(validation)), validation.labels], 1e-12)
                )
            )
        )
        if (f1, -loss) > best:
            best, best_coefficients, best_penalty = (f1, -loss), coefficients, penalty
        report = PenaltyReport(
            index,
            len(penalties),
            penalty,
            f1,
            loss,
            best[0],
            best_penalty,
            converged,
            time.perf_counter() - started,
        )
        history.append(report)
        if on_penalty is not None:
            on_penalty(report)
    _copy_into(model, best_coefficients, mean, scale)
    model.eval()
    return history


def _baseline(recognizer: Recognizer) -> BaselineClassifier:
    if not isinstance(recognizer.model, BaselineClassifier):
        raise TypeError("fit_baseline needs a recogniser created with a BaselineConfig")
    return recognizer.model


def _fit(fitted: LogisticRegression, x: np.ndarray, y: np.ndarray) -> bool:
    """Fit in place; whether L-BFGS converged."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        fitted.fit(x, y)
    return not any(issubclass(w.category, ConvergenceWarning) for w in caught)


def _full_coefficients(fitted: LogisticRegression, classes: int) -> tuple[np.ndarray, np.ndarray]:
    """(classes, F) weights and (classes,) biases over the whole vocabulary: sklearn's are
    over the classes training had, and binary problems have one row."""
    coef, intercept = fitted.coef_.copy(), fitted.intercept_.copy()
    if len(fitted.classes_) == 2:  # sigmoid(w·x + b) is the softmax of ±(w·x + b)/2
        coef, intercept = np.vstack([-coef / 2, coef / 2]), np.array([-1, 1]) * intercept / 2
    weight = np.zeros((classes, coef.shape[1]))
    bias = np.full(classes, intercept.min() - ABSENT_CLASS_GAP)
    weight[fitted.classes_], bias[fitted.classes_] = coef, intercept
    return weight, bias


def _probabilities(coefficients: tuple[np.ndarray, np.ndarray], x: np.ndarray) -> np.ndarray:
    weight, bias = coefficients
    logits = x @ weight.T + bias
    logits -= logits.max(axis=1, keepdims=True)
    p = np.exp(logits)
    return p / p.sum(axis=1, keepdims=True)


def _copy_into(
    model: BaselineClassifier,
    coefficients: tuple[np.ndarray, np.ndarray],
    mean: np.ndarray,
    scale: np.ndarray,
) -> None:
    weight, bias = coefficients
    with torch.no_grad():
        model.weight.copy_(torch.from_numpy(weight))
        model.bias.copy_(torch.from_numpy(bias))
        model.feature_mean.copy_(torch.from_numpy(mean))
        model.feature_scale.copy_(torch.from_numpy(scale))
