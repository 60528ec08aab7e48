"""Gesture instances as the loop sees them: the one meaning of "repeat" for the commander and
both decision rules, and the re-confirmation that keeps a held motion going.

The commander cannot see where one performance ends and the next begins, so an instance is
defined from what the recogniser observes. An instance of class c starts with a decision of c
and goes on while the windows keep showing c (c is their top class, Null included in the
running) with no gap (hops whose window shows anything else, or no window at all) longer than
``CONTINUES_S``. A decision of c while its instance goes on is a *repeat*: the commander
refreshes a motion by it and never applies a one-shot command (Slow Down, Take Photo, Engine
Start...) twice, however long the gesture is held and whatever single windows in it were
rejected. While the instance goes on, its class is re-confirmed (a repeat decision) every
``SUSTAIN_EVERY_S``, so a motion lasts, without gaps, as long as it is recognised, and stops
within the commander's timeout after it is not.

Two deliberate performances of one gesture count as two when the windows show something else
(the rest, mostly) for more than ``CONTINUES_S`` between them: with 3 s windows, that takes
about 2.5 s of rest (the windows show the rest about 1.5 s after a gesture ends). Two Slow
Downs a second apart are one.
"""

from __future__ import annotations

import math

import numpy as np

from simgesture.recognition.decisions.rules import with_null_column

CONTINUES_S = 1.0  # s of windows not showing an instance's class that end it
SUSTAIN_EVERY_S = 0.5  # s between re-confirmations of an instance still shown


def shown_class(scores: np.ndarray | None, null: float | None) -> int | None:
    """The class a window shows: its top fused score, None when Null tops it (or no window)."""
    if scores is None:
        return None
    top = int(np.argmax(with_null_column(np.asarray(scores, float), null)))
    return None if top == len(scores) else top


class Instances:
    """The instance going on, hop by hop: ``observe`` each hop's window, then ``accept`` a
    decision (is it a repeat?) or ask whether one is due to ``sustain``."""

    def __init__(self) -> None:
        self.current: int | None = None  # the class of the instance going on
        self._last_shown = -math.inf  # when a window last showed it
        self._last_confirmed = -math.inf

    def observe(self, t: float, shown: int | None) -> None:
        """The class the window at ``t`` shows (None: Null, or no window)."""
        if self.current is not None and shown == self.current:
            self._last_shown = t
        elif self.current is not None and t - self._last_shown > CONTINUES_S:
            self.current = None

    def accept(self, t: float, decided: int) -> bool:
        """A decision of ``decided`` at ``t``: whether it repeats the instance going on."""
        repeat = decided == self.current
        self.current, self._last_shown, self._last_confirmed = decided, t, t
        return repeat

    def sustain(self, t: float) -> int | None:
        """The class to re-confirm at ``t``: the instance's, when a window showed it at ``t``
        and the last confirmation is ``SUSTAIN_EVERY_S`` old; else None."""
        due = t - self._last_confirmed >= SUSTAIN_EVERY_S - 1e-9
        if self.current is None or self._last_shown != t or not due:
            return None
        self._last_confirmed = t
        return self.current

    def end(self) -> None:
        """Sensing was lost: no instance goes on over it."""
        self.current = None
