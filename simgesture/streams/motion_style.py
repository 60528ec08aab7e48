"""How a person performs: a performer's ``MotionStyle`` and the ``Emphasis`` of one
performance."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from simgesture.streams.operator import NUM_JOINTS
from simgesture.vocabulary import Gesture


@dataclass(frozen=True)
class MotionStyle:
    """How one person performs (fixed per participant, nudged per session)."""

    amplitude: float = 1.0  # scales oscillation amplitudes
    tempo: float = 1.0  # > 1 is faster: divides durations and periods
    posture: np.ndarray = field(default_factory=lambda: np.zeros(NUM_JOINTS))  # rad, added
    left_handed: bool = False  # one-armed gestures done with the left arm
    icao_convention: bool = False  # Left/Right performed as a marshaller facing a pilot
    variants: dict[Gesture, int] = field(default_factory=dict)  # preferred variant per gesture


@dataclass(frozen=True)
class Emphasis:
    """How one performance departs from the performer's usual: both factors multiply the
    ``MotionStyle``'s. Amplitude scales the repeated motions (beckoning, fanning, circling);
    held gestures (Brake, Stop, Take Photo) are emphasised by tempo alone, held longer. With
    ``other_convention``, Left and Right are performed in the side convention the performer
    does not usually use."""

    amplitude: float = 1.0  # > 1 is larger
    tempo: float = 1.0  # < 1 is slower
    # Left and Right in the other side convention than the performer's usual (see
    # ``SIDE_CONVENTION_GESTURES``): what a person does who has seen them read the other way.
    other_convention: bool = False

    def __post_init__(self) -> None:
        for name in ("amplitude", "tempo"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"Emphasis.{name} must be a positive number, got {value!r}")

    def applied_to(self, style: MotionStyle) -> MotionStyle:
        """``style`` performing with this emphasis."""
        if self == NORMAL:
            return style
        return dataclasses.replace(
            style,
            amplitude=style.amplitude * self.amplitude,
            tempo=style.tempo * self.tempo,
            icao_convention=style.icao_convention != self.other_convention,
        )


NORMAL = Emphasis()  # the performer's usual
# The gestures whose side depends on the convention: ICAO's marshaller, facing the pilot,
# performs Left with the arms the other way round from an operator turning egocentrically.
SIDE_CONVENTION_GESTURES = frozenset({Gesture.LEFT, Gesture.RIGHT})
