"""The gesture vocabulary: 20 aircraft-marshalling classes plus Null (ids of the study's label
map; docs/gestures.md describes each, its confusions and its commands), and the vehicles the
commands drive."""

from __future__ import annotations

import enum


class Gesture(enum.IntEnum):
    """A gesture class; the value is the class id."""

    BRAKE = 0
    BRAKE_FIRE_LEFT = 1
    BRAKE_FIRE_RIGHT = 2
    COME_CLOSE = 3
    CUT_ENGINE_LEFT = 4
    CUT_ENGINE_RIGHT = 5
    DOWN = 6
    ENGINE_START_LEFT = 7
    ENGINE_START_RIGHT = 8
    FOLLOW = 9
    LEFT = 10
    MOVE_AWAY = 11
    NEGATIVE = 12
    RELEASE_BRAKE = 13
    RIGHT = 14
    SLOW_DOWN = 15
    STOP = 16
    STRAIGHT = 17
    TAKE_PHOTO = 18
    UP = 19
    NULL = 20

    @property
    def label(self) -> str:
        """The class name as datasets spell it ("Brake Fire Left")."""
        return _LABELS[self]

    @classmethod
    def from_label(cls, label: str) -> Gesture:
        """The gesture a label names (case- and space-insensitive); a clear error otherwise."""
        key = " ".join(label.split()).casefold()
        for gesture, name in _LABELS.items():
            if name.casefold() == key or gesture.name.casefold() == key.replace(" ", "_"):
                return gesture
        raise ValueError(
            f"unknown gesture {label!r}; expected one of: {', '.join(CLASS_NAMES)}"
            f" or {NULL_LABEL!r}"
        )

    @property
    def mirror(self) -> Gesture:
        """The mirror-image class (Left ↔ Right and the L/R pairs); itself when symmetric."""
        return _MIRROR.get(self, self)


_LABELS = {g: g.name.replace("_", " ").title() for g in Gesture}
GESTURES: tuple[Gesture, ...] = tuple(g for g in Gesture if g is not Gesture.NULL)
CLASS_NAMES: tuple[str, ...] = tuple(g.label for g in GESTURES)
NULL_LABEL = Gesture.NULL.label
SYNC_LABEL = "Clap"


def vocabulary_order(classes: list[str]) -> list[int]:
    """For each gesture of the vocabulary in order, the index of its class in ``classes`` (a
    recogniser's outputs, matched by name, never by position); ``ValueError`` naming the
    gestures ``classes`` lacks."""
    missing = [name for name in CLASS_NAMES if name not in classes]
    if missing:
        raise ValueError(f"the classes lack the gestures {', '.join(missing)}")
    return [classes.index(name) for name in CLASS_NAMES]


_PAIRS = (
    (Gesture.BRAKE_FIRE_LEFT, Gesture.BRAKE_FIRE_RIGHT),
    (Gesture.CUT_ENGINE_LEFT, Gesture.CUT_ENGINE_RIGHT),
    (Gesture.ENGINE_START_LEFT, Gesture.ENGINE_START_RIGHT),
    (Gesture.LEFT, Gesture.RIGHT),
)
_MIRROR = {**dict(_PAIRS), **{b: a for a, b in _PAIRS}}


class Vehicle(enum.StrEnum):
    """A vehicle kind, a string as scenario files, JSON and the vehicle models name it."""

    QUADROTOR = "quadrotor"
    ROVER = "rover"


class Command(enum.Enum):
    """What a gesture asks of a vehicle (see the command table of docs/gestures.md)."""

    START = "start"  # quadrotor: arm and take off; rover: enable the motors
    CUT = "cut"  # quadrotor: land, then disarm (never in the air); rover: disable the motors
    FORWARD = "forward"
    TURN_LEFT = "turn_left"  # quadrotor: strafe left; rover: turn left in place
    TURN_RIGHT = "turn_right"
    CLIMB = "climb"
    DESCEND = "descend"
    APPROACH = "approach"  # along the line to the operator, down to a stand-off distance
    RETREAT = "retreat"
    FOLLOW = "follow"  # keep a fixed offset from the operator
    SLOW_DOWN = "slow_down"  # halve the speed limit (repeatable, with a floor)
    STOP = "stop"  # controlled stop to hover / standstill
    BRAKE = "brake"  # stop and latch: motion commands are ignored until RELEASE
    RELEASE = "release"
    HAZARD_LEFT = "hazard_left"  # stop, move away from that side, hold, mark the hazard
    HAZARD_RIGHT = "hazard_right"
    CANCEL = "cancel"  # cancel the last command and hold
    PHOTO = "photo"


MOTIONS = frozenset(
    {
        Command.FORWARD,
        Command.TURN_LEFT,
        Command.TURN_RIGHT,
        Command.CLIMB,
        Command.DESCEND,
        Command.APPROACH,
        Command.RETREAT,
        Command.FOLLOW,
    }
)

_COMMON = {
    Gesture.ENGINE_START_LEFT: Command.START,
    Gesture.ENGINE_START_RIGHT: Command.START,
    Gesture.CUT_ENGINE_LEFT: Command.CUT,
    Gesture.CUT_ENGINE_RIGHT: Command.CUT,
    Gesture.STRAIGHT: Command.FORWARD,
    Gesture.LEFT: Command.TURN_LEFT,
    Gesture.RIGHT: Command.TURN_RIGHT,
    Gesture.COME_CLOSE: Command.APPROACH,
    Gesture.MOVE_AWAY: Command.RETREAT,
    Gesture.FOLLOW: Command.FOLLOW,
    Gesture.SLOW_DOWN: Command.SLOW_DOWN,
    Gesture.STOP: Command.STOP,
    Gesture.BRAKE: Command.BRAKE,
    Gesture.RELEASE_BRAKE: Command.RELEASE,
    Gesture.BRAKE_FIRE_LEFT: Command.HAZARD_LEFT,
    Gesture.BRAKE_FIRE_RIGHT: Command.HAZARD_RIGHT,
    Gesture.NEGATIVE: Command.CANCEL,
    Gesture.TAKE_PHOTO: Command.PHOTO,
}
COMMAND_TABLE: dict[Vehicle, dict[Gesture, Command]] = {
    Vehicle.QUADROTOR: {**_COMMON, Gesture.UP: Command.CLIMB, Gesture.DOWN: Command.DESCEND},
    Vehicle.ROVER: dict(_COMMON),  # Up and Down mean nothing to a ground vehicle
}
