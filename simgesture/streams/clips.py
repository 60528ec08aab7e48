"""Clips: keyframe poses on their own time axis, blended with a C2 (quintic) easing so that
accelerations stay continuous, plus oscillations layered on top (a repeated motion: beckoning,
fanning, circling); ``ClipBuilder`` writes one as moves, holds and oscillations."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simgesture.streams.motion_style import MotionStyle
from simgesture.streams.operator import LIMB, NUM_JOINTS
from simgesture.streams.poses import DEG, REST, mirror

SHAPES = ("sine", "raised", "clap")


def _ease(s: np.ndarray) -> np.ndarray:
    """Quintic smootherstep: zero velocity and acceleration at both ends."""
    return s * s * s * (s * (6.0 * s - 15.0) + 10.0)


@dataclass(frozen=True)
class Oscillation:
    """A repeated motion of some joints, added to the held pose from ``start`` for
    ``cycles`` periods. Shapes: "sine" (faded in and out over a quarter period), "raised"
    (one-sided, (1 - cos)/2: leaves the pose and comes back each cycle), "clap" (hands meet
    once a cycle with a sharp stop, ``softness`` seconds)."""

    joints: tuple[int, ...]
    amplitude: np.ndarray  # (len(joints),) radians
    period: float
    start: float
    cycles: float
    shape: str = "sine"
    phase: np.ndarray | float = 0.0  # per joint, radians (sine only)
    softness: float = 0.012

    @property
    def end(self) -> float:
        return self.start + self.cycles * self.period

    def value(self, t: np.ndarray) -> np.ndarray:
        """Offsets (len(t), len(joints)); zero outside [start, end]."""
        local = np.clip(t - self.start, 0.0, self.cycles * self.period)
        angle = 2.0 * math.pi * local / self.period
        if self.shape == "raised":
            wave = (0.5 * (1.0 - np.cos(angle)))[:, None] * np.ones(len(self.joints))
        elif self.shape == "clap":
            eps = math.sin(math.pi * self.softness / self.period)
            gap = (np.sqrt(np.cos(angle / 2.0) ** 2 + eps * eps) - eps) / (
                math.sqrt(1.0 + eps * eps) - eps
            )
            wave = (1.0 - gap)[:, None] * np.ones(len(self.joints))
        else:
            fade_time = 0.25 * self.period
            span = self.cycles * self.period
            fade = _ease(np.clip(np.minimum(local, span - local) / fade_time, 0.0, 1.0))
            wave = fade[:, None] * np.sin(angle[:, None] + np.asarray(self.phase))
        return wave * self.amplitude

    def contact_times(self) -> np.ndarray:
        """For a clap: the clip times at which the hands meet."""
        return self.start + (np.arange(int(self.cycles)) + 0.5) * self.period


@dataclass(frozen=True)
class Clip:
    """A motion on its own time axis [0, duration]."""

    times: np.ndarray  # (K,) keyframe times, increasing, starting at 0
    poses: np.ndarray  # (K, 23)
    oscillations: tuple[Oscillation, ...] = ()

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """Joint angles (len(t), 23) at clip times ``t`` (clamped to the clip)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        span = self.times[k + 1] - self.times[k]
        s = np.divide(t - self.times[k], span, out=np.zeros_like(t), where=span > 0)
        q = self.poses[k] + _ease(s)[:, None] * (self.poses[k + 1] - self.poses[k])
        for osc in self.oscillations:
            q[:, list(osc.joints)] += osc.value(t)
        return q

    def mirrored(self) -> Clip:
        """The mirror-image clip (arms swapped)."""
        swap = _swap_limbs(np.arange(NUM_JOINTS))
        oscillations = tuple(
            Oscillation(
                tuple(int(swap[j]) for j in o.joints),
                o.amplitude * np.array([-1.0 if j in (0, 2) else 1.0 for j in o.joints]),
                o.period,
                o.start,
                o.cycles,
                o.shape,
                o.phase,
                o.softness,
            )
            for o in self.oscillations
        )
        return Clip(self.times, mirror(self.poses), oscillations)


def _swap_limbs(index: np.ndarray) -> np.ndarray:
    out = index.copy()
    out[LIMB["right"]], out[LIMB["left"]] = index[LIMB["left"]], index[LIMB["right"]]
    return out


class ClipBuilder:
    """Write a clip as a sequence of moves, holds and oscillations."""

    def __init__(self, style: MotionStyle, start: np.ndarray = REST) -> None:
        self.style = style
        self._times = [0.0]
        self._poses = [start]
        self._oscillations: list[Oscillation] = []

    @property
    def now(self) -> float:
        return self._times[-1]

    def move(self, seconds: float, target: np.ndarray) -> ClipBuilder:
        self._times.append(self.now + seconds / self.style.tempo)
        self._poses.append(target)
        return self

    def hold(self, seconds: float) -> ClipBuilder:
        return self.move(seconds, self._poses[-1])

    def oscillate(
        self,
        joints: Sequence[int],
        amplitude_deg: Sequence[float],
        period: float,
        cycles: float,
        shape: str = "sine",
        phase_deg: Sequence[float] | float = 0.0,
    ) -> ClipBuilder:
        period /= self.style.tempo
        amplitude = np.asarray(amplitude_deg, dtype=float) * DEG * self.style.amplitude
        phase = np.asarray(phase_deg, dtype=float) * DEG
        self._oscillations.append(
            Oscillation(tuple(joints), amplitude, period, self.now, cycles, shape, phase)
        )
        self._times.append(self.now + cycles * period)
        self._poses.append(self._poses[-1])
        return self

    def build(self) -> Clip:
        poses = np.array(self._poses)
        # Posture offsets apply everywhere but the first and last pose (the shared rest), so
        # that consecutive clips still join.
        poses[1:-1] += self.style.posture
        return Clip(np.array(self._times), poses, tuple(self._oscillations))
