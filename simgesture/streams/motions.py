"""The motion library: every gesture of the vocabulary, Null behaviours and the clap pattern,
as parametric clips of joint angles for the operator model.

A ``Clip`` (``clips``) is keyframe poses (``poses``) on its own time axis, blended with a C2
(quintic) easing so that accelerations stay continuous, plus oscillations layered on top (a
repeated motion: beckoning, fanning, circling). ``build_gesture`` (``gesture_motions``) turns a
gesture and a performer's ``MotionStyle`` into a clip; the per-instance variation (cycle count,
tempo within the table's ranges) comes from the generator it is given, and an ``Emphasis``
(``motion_style``) makes one performance larger or slower than the performer's usual (a person
repeating a gesture that got no response). Angles follow the conventions documented in
assets/operator/operator.xml; docs/gestures.md lists the poses and timings.

This module writes the Null behaviours (``build_null``) and the clap pattern (``build_claps``)
and re-exports the names of the modules above, so that the library is imported from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simgesture.streams.clips import SHAPES, Clip, ClipBuilder, Oscillation
from simgesture.streams.gesture_motions import (
    IN,
    OUT,
    VARIANTS,
    GestureBuilder,
    Variation,
    build_gesture,
)
from simgesture.streams.motion_style import (
    NORMAL,
    SIDE_CONVENTION_GESTURES,
    Emphasis,
    MotionStyle,
)
from simgesture.streams.poses import DEG, HANDS, REST, REST_ARM, arm, joint, mirror, pose

__all__ = [
    "DEG",
    "HANDS",
    "IN",
    "NORMAL",
    "NULL_BEHAVIOURS",
    "OUT",
    "REST",
    "REST_ARM",
    "SHAPES",
    "SIDE_CONVENTION_GESTURES",
    "VARIANTS",
    "ClapClip",
    "Clip",
    "ClipBuilder",
    "Emphasis",
    "GestureBuilder",
    "MotionStyle",
    "Oscillation",
    "Variation",
    "arm",
    "build_claps",
    "build_gesture",
    "build_null",
    "joint",
    "mirror",
    "pose",
]


NULL_BEHAVIOURS = ("idle", "weight_shift", "adjust_watch", "touch_face", "arms_crossed")


def build_null(kind: str, seconds: float, style: MotionStyle, rng: np.random.Generator) -> Clip:
    """A Null behaviour lasting ``seconds``: standing idle, shifting weight, small adjustments."""
    if kind not in NULL_BEHAVIOURS:
        raise ValueError(f"unknown Null behaviour {kind!r}; expected one of {NULL_BEHAVIOURS}")
    b = ClipBuilder(MotionStyle(tempo=1.0, posture=style.posture))
    move = min(0.35 * seconds, 0.8)
    side = "left" if rng.random() < 0.5 else "right"
    if kind == "idle":
        b.hold(seconds)
    elif kind == "weight_shift":
        lean = float(rng.uniform(2.0, 4.0)) * (1 if side == "left" else -1)
        b.move(move, pose(REST_ARM, "relaxed", REST_ARM, "relaxed", (lean, 0.0, 0.0)))
        b.hold(seconds - 2 * move).move(move, REST)
    else:
        target = {
            "adjust_watch": arm(40, 5, 60, 100, 30),
            "touch_face": arm(60, 15, 45, 135, 0),
            "arms_crossed": arm(25, 0, 80, 100, 0),
        }[kind]
        reach = pose(target, "relaxed", REST_ARM, "relaxed")
        if kind == "arms_crossed":
            reach = pose(target, "relaxed", target, "relaxed")
        b.move(move, reach if side == "right" else mirror(reach))
        b.hold(seconds - 2 * move).move(move, REST)
    return b.build()


@dataclass(frozen=True)
class ClapClip:
    """The synchronisation pattern: ``clip`` and the clip times at which the hands meet."""

    clip: Clip
    contacts: np.ndarray


def build_claps(style: MotionStyle, rng: np.random.Generator, claps: int = 5) -> ClapClip:
    """Hands together in front of the chest ``claps`` times, about twice a second."""
    apart = arm(50, 10, 30, 80, 0)
    b = ClipBuilder(MotionStyle(tempo=1.0, posture=style.posture))
    b.move(0.8, pose(apart, "open", apart, "open"))
    b.oscillate(
        [joint("right", "shoulder_rot"), joint("left", "shoulder_rot")],
        [30, 30],
        float(rng.uniform(0.45, 0.6)),
        claps,
        shape="clap",
    )
    b.move(0.8, REST)
    clip = b.build()
    return ClapClip(clip, clip.oscillations[0].contact_times())
