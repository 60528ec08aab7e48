"""How a person insists: a gesture the vehicle did not answer is repeated, larger or slower.

An operator judges an answer only from what it sees (``MissionView``: mode, armed, the
commander's displayed motion, speed scale, the current goal), never from the recogniser's
scores or decisions. After an unanswered gesture it keeps watching for ``patience_s`` (a late
answer still counts), then repeats it with an ``Emphasis`` that grows with each repeat, up to
``max_repeats`` in a row; an answer brings the next performance back to normal size. How
patient a person is and how they exaggerate are ``Habits``, drawn per operator from its seed.

People also learn from a mirrored answer. Left and Right have two side conventions (ICAO's
marshaller faces the pilot, so its Left is the other's Right, arms the other way round): an
operator who sees a Left answered by a turn to the right ``switch_after`` times in a row
changes convention for Left and Right from then on (``Emphasis.other_convention``), and back
again should the other convention be read the other way too.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from simgesture.envs.modes import FlightMode, mode_in
from simgesture.streams.motions import NORMAL, SIDE_CONVENTION_GESTURES, Emphasis
from simgesture.vocabulary import COMMAND_TABLE, MOTIONS, Command, Gesture, Vehicle

if TYPE_CHECKING:
    from simgesture.missions.mission_view import MissionView

AMPLITUDE_CAP = 1.5  # the most an emphasised performance enlarges the usual one
TEMPO_FLOOR = 0.7  # the slowest, as a fraction of the usual tempo
HAZARDS = frozenset({Command.HAZARD_LEFT, Command.HAZARD_RIGHT})


@dataclass(frozen=True)
class Performance:
    """A gesture as the operator means to perform it."""

    gesture: Gesture
    emphasis: Emphasis = NORMAL
    repeat: int = 0  # 0: a first try; k: the k-th repeat in a row of an unanswered gesture


@dataclass(frozen=True)
class Habits:
    """One person's way of insisting."""

    patience_s: float  # how long, after finishing, they watch for a late answer
    max_repeats: int  # emphasised repeats in a row before giving up
    rest_s: float  # after giving up: the pause before starting over at normal size
    amplitude_gain: float  # per repeat, compounded (1.0: never larger)
    tempo_gain: float  # per repeat, compounded (1.0: never slower)
    switch_after: int  # mirrored answers to a Left or Right in a row before changing sides

    @classmethod
    def draw(cls, rng: np.random.Generator) -> Habits:
        """A person: some exaggerate, some slow down, most do both."""
        patience = float(rng.uniform(0.3, 1.5))
        max_repeats = int(rng.integers(2, 5))
        rest = float(rng.uniform(2.0, 5.0))
        amplitude, tempo = float(rng.uniform(1.1, 1.3)), float(rng.uniform(0.8, 0.9))
        manner = rng.choice(3, p=(0.3, 0.2, 0.5))  # larger only, slower only, both
        switch_after = int(rng.integers(1, 4))
        return cls(
            patience,
            max_repeats,
            rest,
            1.0 if manner == 1 else amplitude,
            1.0 if manner == 0 else tempo,
            switch_after,
        )

    def emphasis(self, repeat: int, rng: np.random.Generator) -> Emphasis:
        """The ``repeat``-th repeat's emphasis: the gains compounded, jittered, capped."""
        if repeat == 0:
            return NORMAL
        jitter = rng.uniform(0.97, 1.03, 2)  # small enough to keep repeats growing
        amplitude = _compounded(self.amplitude_gain, repeat, float(jitter[0]))
        tempo = _compounded(self.tempo_gain, repeat, float(jitter[1]))
        return Emphasis(min(AMPLITUDE_CAP, amplitude), max(TEMPO_FLOOR, tempo))


def _compounded(gain: float, repeat: int, jitter: float) -> float:
    """``gain`` applied ``repeat`` times, jittered; a gain of 1 (a habit the person lacks)
    stays 1."""
    return 1.0 if gain == 1.0 else gain**repeat * jitter


def shows(command: Command | None, before: MissionView, now: MissionView) -> bool:
    """``now`` shows the vehicle doing what ``command`` asked for when ``before`` was seen."""
    if command is None:
        return False  # a gesture this vehicle cannot obey: nothing to see
    if command is Command.START:
        return now.armed
    if command is Command.CUT:
        return not now.armed or mode_in(now.mode, FlightMode.LANDING, FlightMode.LANDED)
    if command is Command.STOP:
        return now.moving_command == "hold"
    if command is Command.CANCEL:
        return now.moving_command == "hold" or now.speed_scale > before.speed_scale
    if command is Command.BRAKE:
        return now.moving_command == "brake_latched"
    if command is Command.RELEASE:
        return now.moving_command != "brake_latched"
    if command is Command.SLOW_DOWN:
        return now.speed_scale < before.speed_scale
    if command is Command.PHOTO:  # the goal moves on once a photo shows its target
        return now.finished or now.target != before.target
    assert command in MOTIONS or command in HAZARDS, command
    return now.moving_command == command.value


@dataclass
class _Attempt:
    performance: Performance
    before: MissionView
    answered: bool = False
    mirrored: bool = False  # answered by the mirror gesture's command instead
    free_since: float | None = None  # the first look once the performance was over


class Persistence:
    """Remembers the last gesture asked for, whether the vehicle answered it, and repeats it.

    ``see`` every view the operator gets while performing; ``look`` whenever free to perform
    (``repeat`` and ``ask`` look first). ``start`` a new gesture; ``repeat`` the last one if
    it went unanswered; ``ask`` does whichever a reactive person would."""

    def __init__(self, vehicle: Vehicle, habits: Habits, rng: np.random.Generator) -> None:
        self._table = COMMAND_TABLE[vehicle]
        self.habits, self._rng = habits, rng
        self._last: _Attempt | None = None
        self._earlier: Gesture | None = None
        self.other_convention = False  # Left and Right now performed the other way round
        self._mirrored_in_a_row = 0

    @property
    def last(self) -> Gesture | None:
        """The gesture last asked for."""
        return self._last.performance.gesture if self._last else None

    @property
    def recent(self) -> tuple[Gesture, ...]:
        """The last two gestures asked for: what the operator remembers asking."""
        return tuple(g for g in (self._earlier, self.last) if g is not None)

    @property
    def unanswered(self) -> Gesture | None:
        """The gesture last asked for, if the vehicle has not (visibly) done it."""
        return None if self._last is None or self._last.answered else self.last

    def given_up(self, view: MissionView) -> bool:
        """The last gesture went unanswered through all the repeats this person makes."""
        attempt = self._last
        return (
            attempt is not None
            and not attempt.answered
            and attempt.free_since is not None
            and attempt.performance.repeat >= self.habits.max_repeats
            and self._waited(view) >= self.habits.patience_s
        )

    def see(self, view: MissionView) -> None:
        attempt = self._last
        if not attempt or attempt.answered:
            return
        gesture = attempt.performance.gesture
        attempt.answered = shows(self._table.get(gesture), attempt.before, view)
        if gesture not in SIDE_CONVENTION_GESTURES:
            return
        if attempt.answered:
            self._mirrored_in_a_row = 0
        elif not attempt.mirrored and self._newly_mirrored(gesture, attempt.before, view):
            attempt.mirrored = True
            self._mirrored_in_a_row += 1
            if self._mirrored_in_a_row >= self.habits.switch_after:
                self.other_convention = not self.other_convention
                self._mirrored_in_a_row = 0

    def start(self, gesture: Gesture, view: MissionView) -> Performance:
        """A first try of ``gesture``, at the usual size."""
        return self._record(Performance(gesture, self._sided(gesture, NORMAL)), view)

    def repeat(self, view: MissionView) -> Performance | None:
        """The unanswered gesture again, emphasised; None while still waiting for a late
        answer, once answered, or when the repeats are used up."""
        attempt = self.look(view)
        if attempt is None or attempt.answered or self._waited(view) < self.habits.patience_s:
            return None
        done = attempt.performance.repeat
        if done >= self.habits.max_repeats:
            return None
        gesture = attempt.performance.gesture
        emphasis = self._sided(gesture, self.habits.emphasis(done + 1, self._rng))
        return self._record(Performance(gesture, emphasis, done + 1), view)

    def ask(self, gesture: Gesture | None, view: MissionView) -> Performance | None:
        """``gesture``, as a person who wants it would give it: a first try, or, if it is
        the unanswered one, a repeat after waiting; having given up, a rest, then a first try
        again."""
        attempt = self.look(view)
        if gesture is None:
            return None
        if attempt is None or attempt.answered or gesture is not attempt.performance.gesture:
            return self.start(gesture, view)
        again = self.repeat(view)
        if again is not None or attempt.performance.repeat < self.habits.max_repeats:
            return again
        if self._waited(view) >= self.habits.patience_s + self.habits.rest_s:
            return self.start(gesture, view)
        return None

    def look(self, view: MissionView) -> _Attempt | None:
        """A look when free to perform: the first after a performance starts the wait."""
        self.see(view)
        attempt = self._last
        if attempt is not None and attempt.free_since is None:
            attempt.free_since = view.time
        return attempt

    def _newly_mirrored(self, gesture: Gesture, before: MissionView, now: MissionView) -> bool:
        """The vehicle does what the mirror of ``gesture`` asks for, and did not before."""
        mirror = self._table.get(gesture.mirror)
        return shows(mirror, before, now) and not shows(mirror, before, before)

    def _sided(self, gesture: Gesture, emphasis: Emphasis) -> Emphasis:
        """``emphasis`` in the side convention the person now uses for ``gesture``."""
        if gesture not in SIDE_CONVENTION_GESTURES or not self.other_convention:
            return emphasis
        return replace(emphasis, other_convention=True)

    def _waited(self, view: MissionView) -> float:
        assert self._last is not None and self._last.free_since is not None
        return view.time - self._last.free_since

    def _record(self, performance: Performance, view: MissionView) -> Performance:
        self._earlier = self.last
        self._last = _Attempt(performance, view)
        self.see(view)  # a command already in force is answered at once
        return performance


def persistence_for(vehicle: Vehicle, seed: int) -> Persistence:
    """The persistence of the operator of episode ``seed``: its own generator (stream 11, apart
    from the episode's others) draws its habits and then every repeat's jitter."""
    rng = np.random.default_rng((seed, 11))
    return Persistence(vehicle, Habits.draw(rng), rng)
