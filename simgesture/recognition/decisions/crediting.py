"""The one rule that says what each decision of the recogniser was about, used alike by the
mission score (``missions.scoring``) and the offline replay (``recognition.replay``).

A gesture *instance* is credited with the decisions that fall between its onset and
``CREDIT_S`` after its end (its *credit span*: the recogniser is late, so a decision shortly
after a gesture ends is still about it). Each decision is about at most one instance:

- the latest instance of the decided class whose span holds it: a *hit* (the recogniser may
  still be deciding the previous gesture while the next one starts);
- else the latest instance of any class whose span holds it: a *misreading* of that instance;
- else none: a *false activation*.

*Null time* is the time outside every credit span (the tails included, since a decision there
can never be a false activation), counted on the decision rule's hop grid. False activations
per Null minute and per Null hour are the one false-activation rate of the loop and of replay.

NumPy only: the study's parent process imports the mission score, and must not load torch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CREDIT_S = 2.0  # s after a gesture's end in which a decision is still about it


@dataclass(frozen=True)
class Credit:
    """What each of D decisions was about."""

    instance: np.ndarray  # (D,) int: the gesture instance (index) it is about; -1: none
    hit: np.ndarray  # (D,) bool: it names its instance's class

    @property
    def false_activation(self) -> np.ndarray:
        """(D,) bool: about no gesture at all."""
        return self.instance < 0

    @property
    def misreading(self) -> np.ndarray:
        """(D,) bool: about a gesture of another class."""
        return (self.instance >= 0) & ~self.hit


def in_span(
    times: np.ndarray, onsets: np.ndarray, ends: np.ndarray, within: float = CREDIT_S
) -> np.ndarray:
    """(G, T) bool: time t falls in instance g's credit span ``[onset, end + within]``."""
    times = np.asarray(times, dtype=float)
    return (times[None, :] >= np.asarray(onsets, dtype=float)[:, None]) & (
        times[None, :] <= np.asarray(ends, dtype=float)[:, None] + within
    )


def credit(
    times: np.ndarray,
    decided: np.ndarray,
    onsets: np.ndarray,
    ends: np.ndarray,
    classes: np.ndarray,
    within: float = CREDIT_S,
) -> Credit:
    """Credit decisions (``times``, ``decided`` classes) to gesture instances (``onsets``,
    ``ends``, ``classes``, in order of onset), by the rule of this module."""
    if within < 0:
        raise ValueError(f"the credit span must be >= 0 s, got {within}")
    decided, classes = np.asarray(decided), np.asarray(classes)
    if len(onsets) and np.any(np.diff(onsets) < 0):
        raise ValueError("gesture instances must be in order of onset")
    inside = in_span(times, onsets, ends, within)  # (G, D)
    own = inside & (decided[None, :] == classes[:, None])
    latest = np.arange(len(onsets))[:, None]
    latest_own = np.where(own, latest, -1).max(axis=0, initial=-1)
    latest_any = np.where(inside, latest, -1).max(axis=0, initial=-1)
    hit = latest_own >= 0
    return Credit(np.where(hit, latest_own, latest_any), hit)


def hop_grid(end_time: float, hop_s: float) -> np.ndarray:
    """The decision rule's hop times in ``(0, end_time]``."""
    if not hop_s > 0:
        raise ValueError(f"hop_s must be positive, got {hop_s}")
    return np.arange(1, int(np.floor(end_time / hop_s + 1e-9)) + 1) * hop_s


def null_minutes(
    hop_times: np.ndarray,
    onsets: np.ndarray,
    ends: np.ndarray,
    hop_s: float,
    within: float = CREDIT_S,
    counted: np.ndarray | None = None,
) -> float:
    """Minutes of Null time: the hops outside every credit span (of those ``counted``, all
    by default), each worth ``hop_s``."""
    outside = ~in_span(hop_times, onsets, ends, within).any(axis=0)
    if counted is not None:
        outside &= counted
    return float(outside.sum()) * hop_s / 60.0
