"""What a choice of operating points must achieve (``Targets``): recall of deliberate
gestures, a budget of unwanted decisions per Null minute, and the small share of it the
dangerous classes may take. Kept apart so that the command line can show the defaults without
loading a model."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from simgesture.recognition.decisions.crediting import CREDIT_S

# The harmful side of each dangerous pair of docs/gestures.md ("What a misreading costs"):
# an unintended engine start or cut, a descent near the ground, an approach to the operator, an
# unintended brake release, a start of motion. Their partners (Brake, Stop, Up, Move Away)
# stop the vehicle or take it away from the ground and the operator: falsely accepted they are
# safe, so they keep an ordinary budget rather than give up recall the loop needs.
DANGEROUS_CLASSES = frozenset(
    {
        "Release Brake",
        "Engine Start Left",
        "Engine Start Right",
        "Cut Engine Left",
        "Cut Engine Right",
        "Down",
        "Come Close",
        "Straight",
    }
)


@dataclass(frozen=True)
class Targets:
    recall: float = 0.95  # of deliberate gestures, within credit_s of their end
    unwanted_per_min: float = 0.5  # unwanted decisions per Null minute, summed over classes
    dangerous_share: float = 0.1  # a dangerous class's budget relative to another class's
    credit_s: float = CREDIT_S
    dangerous: frozenset[str] = field(default=DANGEROUS_CLASSES)

    def __post_init__(self) -> None:
        for name, value, low, high in (
            ("recall", self.recall, 0.0, 1.0),
            ("unwanted_per_min", self.unwanted_per_min, 0.0, math.inf),
            ("dangerous_share", self.dangerous_share, 0.0, 1.0),
            ("credit_s", self.credit_s, 0.0, 60.0),
        ):
            if not (math.isfinite(value) and low <= value <= high) or (
                name == "dangerous_share" and value == 0
            ):
                bound = "(0, 1]" if name == "dangerous_share" else f"[{low:g}, {high:g}]"
                raise ValueError(f"--{name.replace('_', '-')}: must be in {bound}, got {value!r}")

    def budgets(self, classes: Sequence[str]) -> np.ndarray:
        """(N,) per-class budgets of unwanted decisions per Null minute; they sum to the
        total."""
        weights = np.array([self.dangerous_share if c in self.dangerous else 1.0 for c in classes])
        return self.unwanted_per_min * weights / weights.sum()
