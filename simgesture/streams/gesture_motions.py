"""The gestures of the vocabulary as clips: how the synthetic operator performs each one, with
its variants, handedness and side convention; docs/gestures.md lists the poses and timings."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from simgesture.streams.clips import Clip, ClipBuilder
from simgesture.streams.motion_style import (
    NORMAL,
    SIDE_CONVENTION_GESTURES,
    Emphasis,
    MotionStyle,
)
from simgesture.streams.poses import REST, REST_ARM, arm, joint, pose
from simgesture.vocabulary import Gesture


@dataclass
class Variation:
    """Per-instance choices within the vocabulary's ranges, from one generator."""

    rng: np.random.Generator
    variant: int = 0

    def uniform(self, low: float, high: float) -> float:
        return float(self.rng.uniform(low, high))

    def count(self, low: int, high: int) -> int:
        return int(self.rng.integers(low, high + 1))


GestureBuilder = Callable[[ClipBuilder, Variation], None]
IN, OUT = 0.7, 0.7  # s, rest → start pose and back


def _brake(b: ClipBuilder, v: Variation, closing: bool) -> None:
    up = arm(0, 95, -90, 90, 0)
    first, second = ("open", "fist") if closing else ("fist", "open")
    b.move(IN, pose(up, first, REST_ARM, "relaxed")).hold(v.uniform(0.4, 0.6))
    b.move(v.uniform(0.3, 0.5), pose(up, second, REST_ARM, "relaxed"))
    b.hold(v.uniform(1.0, 1.5) if closing else v.uniform(0.8, 1.2))
    b.move(OUT, REST)


def _brake_fire(b: ClipBuilder, v: Variation) -> None:
    """Right-arm fan, left arm points at the (left) wheel."""
    fan = arm(100, 10, 0, 10, 0)
    point = arm(20, 40, 0, 0, 20)
    b.move(IN, pose(fan, "open", point, "point"))
    b.oscillate(
        [joint("right", "shoulder_flex")], [-90], v.uniform(0.8, 1.2), v.count(3, 4), shape="raised"
    )
    b.move(OUT, REST)


def _come_close(b: ClipBuilder, v: Variation) -> None:
    start = arm(70, 5, 0, 30, -90)
    b.move(IN, pose(start, "open", REST_ARM, "relaxed"))
    period, cycles = v.uniform(0.7, 1.0), v.count(3, 4)
    joints, amps = [joint("right", "elbow")], [80.0]
    if v.variant == 1:  # fingers curl in phase with the beckon
        joints, amps = [*joints, joint("right", "index"), joint("right", "fingers")], [80, 60, 60]
    b.oscillate(joints, amps, period, cycles, shape="raised")
    b.move(OUT, REST)


def _cut_engine(b: ClipBuilder, v: Variation) -> None:
    """Left arm points at the (left) engine, right hand slashes at the throat."""
    throat = arm(60, 20, 70, 130, 90)
    point = arm(0, 85, 0, 0, 0)
    b.move(IN, pose(throat, "open", point, "point"))
    b.oscillate(
        [joint("right", "shoulder_rot"), joint("right", "shoulder_abd")],
        [25, 8],
        v.uniform(0.5, 0.8),
        v.count(2, 3),
        phase_deg=[0, 90],
    )
    b.move(OUT, REST)


def _up_down(b: ClipBuilder, v: Variation, up: bool) -> None:
    side_arm = arm(0, 90, -90, 0, -90) if up else arm(0, 90, 0, 0, 0)
    b.move(IN, pose(side_arm, "open", side_arm, "open"))
    b.oscillate(
        [joint("right", "shoulder_abd"), joint("left", "shoulder_abd")],
        [25, 25] if up else [-25, -25],
        v.uniform(0.7, 1.0),
        v.count(3, 4),
        shape="raised",
    )
    b.move(OUT, REST)


def _engine_start(b: ClipBuilder, v: Variation) -> None:
    """Left arm raised points at the (left) engine; right hand circles at head level."""
    circling = arm(0, 85, -90, 100, 0)
    raised = arm(0, 145, 0, 0, 0)
    b.move(IN, pose(circling, "point", raised, "point"))
    b.oscillate(
        [joint("right", "shoulder_abd"), joint("right", "elbow")],
        [10, 15],
        v.uniform(0.6, 0.9),
        v.count(3, 5),
        phase_deg=[0, 90],
    )
    b.move(OUT, REST)


def _follow(b: ClipBuilder, v: Variation) -> None:
    overhead = arm(160, 5, 0, 5, 0)
    b.move(IN, pose(overhead, "point" if v.variant == 1 else "open", REST_ARM, "relaxed"))
    b.hold(0.5)
    b.oscillate([joint("right", "shoulder_flex")], [-70], v.uniform(1.0, 1.5), 2, shape="raised")
    b.move(OUT, REST)


def _turn(b: ClipBuilder, v: Variation) -> None:
    """Left (egocentric): the static arm is on the operator's own left; the right beckons."""
    beckon = arm(0, 85, -90, 45, 0)
    static = arm(0, 90, 0, 0, 0)
    b.move(IN, pose(beckon, "open", static, "point" if v.variant == 1 else "open"))
    b.oscillate([joint("right", "elbow")], [90], v.uniform(0.6, 1.0), v.count(3, 4), shape="raised")
    b.move(OUT, REST)


def _move_away(b: ClipBuilder, v: Variation) -> None:
    wave = arm(50, 45, -90, 90, 0)
    b.move(IN, pose(wave, "open", REST_ARM, "relaxed"))
    b.oscillate([joint("right", "shoulder_rot")], [35], v.uniform(0.6, 0.9), v.count(3, 4))
    b.move(OUT, REST)


def _negative(b: ClipBuilder, v: Variation) -> None:
    down = arm(0, 40, 0, 0, 90)
    b.move(IN, pose(down, "thumb_down", REST_ARM, "relaxed"))
    if v.variant == 1:  # small downward jabs
        b.oscillate(
            [joint("right", "shoulder_abd")],
            [-8],
            v.uniform(0.5, 0.7),
            v.count(2, 3),
            shape="raised",
        )
    else:
        b.hold(v.uniform(1.5, 2.0))
    b.move(OUT, REST)


def _slow_down(b: ClipBuilder, v: Variation) -> None:
    palms_down = arm(30, 5, 0, 10, 90)
    b.move(IN, pose(palms_down, "open", palms_down, "open"))
    b.oscillate(
        [joint("right", "shoulder_flex"), joint("left", "shoulder_flex")],
        [10, 10],
        v.uniform(0.5, 0.8),
        v.count(3, 5),
    )
    b.move(OUT, REST)


def _stop(b: ClipBuilder, v: Variation) -> None:
    out_arm = arm(0, 90, -90, 0, 0)
    over = arm(10, 178, -90, 0, 0)
    b.move(IN, pose(out_arm, "open", out_arm, "open"))
    if v.variant == 1:  # emergency: abrupt, with repeated crossings
        b.move(0.5, pose(over, "open", over, "open"))
        b.oscillate(
            [joint("right", "shoulder_abd"), joint("left", "shoulder_abd")],
            [-30, -30],
            v.uniform(0.5, 0.7),
            v.count(2, 3),
            shape="raised",
        )
    else:
        b.move(v.uniform(1.5, 2.0), pose(over, "open", over, "open"))
        b.hold(v.uniform(0.5, 1.0))
    b.move(OUT, REST)


def _straight(b: ClipBuilder, v: Variation) -> None:
    bent = arm(0, 75, -90, 60, 0)
    b.move(IN, pose(bent, "open", bent, "open"))
    b.oscillate(
        [joint("right", "elbow"), joint("left", "elbow")],
        [90, 90],
        v.uniform(0.8, 1.0),
        v.count(3, 4),
        shape="raised",
    )
    b.move(OUT, REST)


def _take_photo(b: ClipBuilder, v: Variation) -> None:
    frame = arm(88, 25, 60, 120, 0)
    b.move(v.uniform(0.6, 0.8) + 0.2, pose(frame, "l_frame", frame, "l_frame"))
    b.hold(v.uniform(1.5, 2.0))
    b.move(OUT, REST)


# Gestures are written for their "right" form; the left forms are mirror images.
_RIGHT_FORMS: dict[Gesture, GestureBuilder] = {
    Gesture.BRAKE: lambda b, v: _brake(b, v, closing=True),
    Gesture.RELEASE_BRAKE: lambda b, v: _brake(b, v, closing=False),
    Gesture.BRAKE_FIRE_LEFT: _brake_fire,
    Gesture.COME_CLOSE: _come_close,
    Gesture.CUT_ENGINE_LEFT: _cut_engine,
    Gesture.DOWN: lambda b, v: _up_down(b, v, up=False),
    Gesture.UP: lambda b, v: _up_down(b, v, up=True),
    Gesture.ENGINE_START_LEFT: _engine_start,
    Gesture.FOLLOW: _follow,
    Gesture.LEFT: _turn,
    Gesture.MOVE_AWAY: _move_away,
    Gesture.NEGATIVE: _negative,
    Gesture.SLOW_DOWN: _slow_down,
    Gesture.STOP: _stop,
    Gesture.STRAIGHT: _straight,
    Gesture.TAKE_PHOTO: _take_photo,
}
# One-armed gestures a left-handed performer does with the left arm.
_HANDED = {
    Gesture.BRAKE,
    Gesture.RELEASE_BRAKE,
    Gesture.COME_CLOSE,
    Gesture.FOLLOW,
    Gesture.MOVE_AWAY,
    Gesture.NEGATIVE,
}
VARIANTS = {
    Gesture.COME_CLOSE: 2,
    Gesture.FOLLOW: 2,
    Gesture.LEFT: 2,
    Gesture.RIGHT: 2,
    Gesture.NEGATIVE: 2,
    Gesture.STOP: 2,
}


def build_gesture(
    gesture: Gesture, style: MotionStyle, rng: np.random.Generator, emphasis: Emphasis = NORMAL
) -> Clip:
    """The clip of one performance of ``gesture`` (from rest to rest). ``emphasis`` changes
    only this performance; it draws nothing from ``rng``, so the draws stay in step."""
    if gesture is Gesture.NULL:
        raise ValueError("Null is not a gesture to perform; use build_null")
    style = emphasis.applied_to(style)
    performed = gesture
    if style.icao_convention and gesture in SIDE_CONVENTION_GESTURES:
        performed = gesture.mirror  # the marshaller's view: arms the other way round
    mirrored = performed not in _RIGHT_FORMS
    source = performed.mirror if mirrored else performed
    variant = style.variants.get(gesture, 0)
    builder = ClipBuilder(style)
    _RIGHT_FORMS[source](builder, Variation(rng, variant))
    clip = builder.build()
    if mirrored != (style.left_handed and gesture in _HANDED):
        clip = clip.mirrored()
    return clip
