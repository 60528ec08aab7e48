"""The motion library: every gesture of the vocabulary, Null behaviours and the clap pattern,
as parametric clips of joint angles for the operator model.

A ``Clip`` is keyframe poses on its own time axis, blended with a C2 (quintic) easing so that
accelerations stay continuous, plus oscillations layered on top (a repeated motion: beckoning,
fanning, circling). ``build_gesture`` turns a gesture and a performer's ``MotionStyle`` into a
clip; the per-instance variation (cycle count, tempo within the table's ranges) comes from the
generator it is given, and an ``Emphasis`` makes one performance larger or slower than the
performer's usual (a person repeating a gesture that got no response). Angles follow the
conventions documented in assets/operator/operator.xml; docs/gestures.md lists the poses
and timings.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from simgesture.streams.operator import ARM, FINGERS, LIMB, NUM_JOINTS, TORSO
from simgesture.vocabulary import Gesture

DEG = math.pi / 180.0
SHAPES = ("sine", "raised", "clap")


def arm(
    flex: float = 0,
    abd: float = 0,
    rot: float = 0,
    elbow: float = 0,
    pron: float = 0,
    wflex: float = 0,
    wdev: float = 0,
) -> np.ndarray:
    """Arm joint angles (radians) from degrees: shoulder flexion, abduction, internal
    rotation, elbow flexion, pronation, wrist flexion, radial deviation."""
    return np.array([flex, abd, rot, elbow, pron, wflex, wdev]) * DEG


# Hand shapes: flexion (degrees) of thumb, index, middle-to-little.
HANDS = {
    "open": (0.0, 0.0, 0.0),
    "relaxed": (15.0, 25.0, 30.0),
    "fist": (60.0, 95.0, 95.0),
    "point": (60.0, 0.0, 95.0),
    "thumb_down": (0.0, 95.0, 95.0),
    "l_frame": (0.0, 0.0, 95.0),
}


def pose(
    right_arm: np.ndarray,
    right_hand: str,
    left_arm: np.ndarray,
    left_hand: str,
    torso: Sequence[float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """A whole-body pose: the drive vector (23,) in radians."""
    q = np.zeros(NUM_JOINTS)
    q[TORSO] = np.asarray(torso) * DEG
    q[ARM["right"]], q[ARM["left"]] = right_arm, left_arm
    q[FINGERS["right"]] = np.asarray(HANDS[right_hand]) * DEG
    q[FINGERS["left"]] = np.asarray(HANDS[left_hand]) * DEG
    return q


REST_ARM = arm(0, 6, 0, 12, 10)
REST = pose(REST_ARM, "relaxed", REST_ARM, "relaxed")


def mirror(q: np.ndarray) -> np.ndarray:
    """The mirror-image pose(s): arms swapped; torso roll and yaw negated (last axis = joints)."""
    out = np.array(q, copy=True)
    out[..., LIMB["right"]], out[..., LIMB["left"]] = q[..., LIMB["left"]], q[..., LIMB["right"]]
    out[..., 0] *= -1.0
    out[..., 2] *= -1.0
    return out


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


def joint(side: str, name: str) -> int:
    """Index of an arm or finger joint in the drive vector."""
    arm_names = (
        "shoulder_flex",
        "shoulder_abd",
        "shoulder_rot",
        "elbow",
        "pronation",
        "wrist_flex",
        "wrist_dev",
    )
    if name in arm_names:
        return ARM[side].start + arm_names.index(name)
    return FINGERS[side].start + ("thumb", "index", "fingers").index(name)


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
