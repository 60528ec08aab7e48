"""Performances on the reference timeline: clips end to end, and the study's session protocol
(five claps, 80 gesture instances in random order separated by short rests, five claps)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from simgesture.streams.motions import (
    DEG,
    NULL_BEHAVIOURS,
    REST,
    Clip,
    MotionStyle,
    build_claps,
    build_gesture,
    build_null,
)
from simgesture.streams.operator import NUM_JOINTS, TORSO
from simgesture.streams.types import Segment
from simgesture.vocabulary import GESTURES, NULL_LABEL, SYNC_LABEL, Gesture

DIFF_STEP = 0.002  # s, central differences for joint velocities and accelerations


@dataclass(frozen=True)
class Sway:
    """Standing still is never still: slow torso sway, always on (sums of slow sines)."""

    amplitude: np.ndarray  # (3, k) rad
    frequency: np.ndarray  # (3, k) Hz
    phase: np.ndarray  # (3, k) rad

    @classmethod
    def draw(cls, degrees: float, rng: np.random.Generator, components: int = 3) -> Sway:
        return cls(
            rng.uniform(0.3, 1.0, (3, components)) * degrees * DEG / components,
            rng.uniform(0.08, 0.45, (3, components)),
            rng.uniform(0.0, 2 * math.pi, (3, components)),
        )

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        angle = 2 * math.pi * self.frequency[None] * t[:, None, None] + self.phase[None]
        return (self.amplitude[None] * np.sin(angle)).sum(axis=2)


class Timeline:
    """Clips placed end to end on the reference timeline, starting and ending at rest."""

    def __init__(self, start: float = 0.0, sway: Sway | None = None) -> None:
        self._starts: list[float] = []
        self._clips: list[Clip] = []
        self.end = start
        self.sway = sway

    def append(self, clip: Clip) -> float:
        """Place ``clip`` at the end; returns its start time."""
        start = self.end
        self._starts.append(start)
        self._clips.append(clip)
        self.end = start + clip.duration
        return start

    def pose(self, t: np.ndarray) -> np.ndarray:
        """Joint angles (len(t), 23) at reference times ``t`` (rest outside every clip)."""
        t = np.asarray(t, dtype=float)
        q = np.tile(REST, (len(t), 1))
        if self._clips:
            starts = np.array(self._starts)
            index = np.searchsorted(starts, t, side="right") - 1
            for i in np.unique(index[index >= 0]):
                mask = index == i
                local = t[mask] - starts[i]
                inside = local <= self._clips[i].duration
                rows = np.flatnonzero(mask)[inside]
                q[rows] = self._clips[i].evaluate(local[inside])
        if self.sway is not None:
            q[:, TORSO] += self.sway.evaluate(t)
        return q

    def kinematics(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions, velocities and accelerations at ``t`` (central differences)."""
        h = DIFF_STEP
        t = np.asarray(t, dtype=float)
        q = self.pose(np.concatenate([t - h, t, t + h])).reshape(3, len(t), NUM_JOINTS)
        velocity = (q[2] - q[0]) / (2 * h)
        acceleration = (q[2] - 2 * q[1] + q[0]) / (h * h)
        return q[1], velocity, acceleration


@dataclass(frozen=True)
class SessionScript:
    """A performed session: the motion, and the labels on the same timeline."""

    timeline: Timeline
    labels: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        return self.timeline.end


def _clap_burst(
    timeline: Timeline, style: MotionStyle, rng: np.random.Generator, claps: int
) -> Segment:
    burst = build_claps(style, rng, claps)
    start = timeline.append(burst.clip)
    return Segment(start + float(burst.contacts[0]), start + float(burst.contacts[-1]), SYNC_LABEL)


def _rest(
    timeline: Timeline, style: MotionStyle, rng: np.random.Generator, low: float, high: float
) -> Segment:
    kind = NULL_BEHAVIOURS[int(rng.choice(len(NULL_BEHAVIOURS), p=[0.5, 0.2, 0.1, 0.1, 0.1]))]
    seconds = float(rng.uniform(low, high))
    if kind != "idle":
        seconds += 1.0  # room for the adjustment itself
    start = timeline.append(build_null(kind, seconds, style, rng))
    return Segment(start, timeline.end, NULL_LABEL)


def protocol_session(
    style: MotionStyle,
    rng: np.random.Generator,
    fatigue: float = 0.0,
    sway_degrees: float = 1.0,
    repetitions: int = 4,
    claps: int = 5,
    gestures: tuple[Gesture, ...] = GESTURES,
) -> SessionScript:
    """The study's protocol: claps, ``repetitions`` × each gesture shuffled with rests between,
    claps. Labels: a Clap segment per burst (first to last clap), each gesture instance from
    leaving rest to returning to it, and Null for the rests."""
    timeline = Timeline(sway=Sway.draw(sway_degrees, rng))
    labels = [
        _rest(timeline, style, rng, 1.0, 2.0),
        _clap_burst(timeline, style, rng, claps),
        _rest(timeline, style, rng, 1.5, 2.5),
    ]
    order = rng.permutation(np.repeat(np.arange(len(gestures)), repetitions))
    for n, g in enumerate(order):
        progress = n / max(1, len(order) - 1)
        tired = dataclasses.replace(
            style,
            amplitude=style.amplitude * (1 - fatigue * progress),
            tempo=style.tempo * (1 - 0.5 * fatigue * progress),
        )
        start = timeline.append(build_gesture(gestures[g], tired, rng))
        labels.append(Segment(start, timeline.end, gestures[g].label))
        labels.append(_rest(timeline, style, rng, 0.6, 1.8))
    labels.append(_clap_burst(timeline, style, rng, claps))
    labels.append(_rest(timeline, style, rng, 1.0, 2.0))
    return SessionScript(timeline, tuple(labels))
