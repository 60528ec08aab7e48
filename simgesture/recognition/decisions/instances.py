"""Gesture instances as the loop sees them: the one meaning of "repeat" for the commander and
both decision rules.

The commander cannot see where one performance ends and the next begins, so an instance is
defined from what the recogniser observes. An instance of class c starts with a decision of c
and goes on while the windows keep showing c (c is their top class, Null included in the
running) with no gap (hops whose window shows anything else, or no window at all) longer than
``CONTINUES_S``. A decision of c while its instance goes on is a *repeat*: the commander
refreshes a motion by it and never applies a one-shot command (Slow Down, Take Photo, Engine
Start...) twice, however long the gesture is held and whatever single windows in it were
rejected.

Two deliberate performances of one gesture count as two when the windows show something else
(the rest, mostly) for more than ``CONTINUES_S`` between them: with 3 s windows, that takes
about 2.5 s of rest (the windows show the rest about 1.5 s after a gesture ends). Two Slow
Downs a second apart are one.
"""

from __future__ import annotations

import math

import numpy as np

from simgesture.recognition.decisions.rules import with_null_column

# s of windows not showing an instance's class that end it: longer than the windows a held
# gesture's recognition drops, and than the evidence rule's decisions lag its windows
CONTINUES_S = 1.0


def shown_class(scores: np.ndarray | None, null: float | None) -> int | None:
    """The class a window shows: its top fused score; None when Null tops it, when no class
    tops the others (the oracle's window on nothing performed) or when there is no window."""
    if scores is None:
        return None
    full = with_null_column(np.asarray(scores, float), null)
    top = int(np.argmax(full))
    tied = np.count_nonzero(full == full[top]) > 1
    return None if top == len(scores) or tied else top


class Instances:
    """The instance going on, hop by hop: ``observe`` each hop's window, then ``accept`` a
    decision (is it a repeat?)."""

    def __init__(self) -> None:
        self.current: int | None = None  # the class of the instance going on
        self._last_shown = -math.inf  # when a window last showed it

    def observe(self, t: float, shown: int | None) -> None:
        """The class the window at ``t`` shows (None: Null, or no window)."""
        if self.current is not None and shown == self.current:
            self._last_shown = t
        elif self.current is not None and t - self._last_shown > CONTINUES_S:
            self.current = None

    def accept(self, t: float, decided: int) -> bool:
        """A decision of ``decided`` at ``t``: whether it repeats the instance going on."""
        repeat = decided == self.current
        self.current, self._last_shown = decided, t
        return repeat

    def end(self) -> None:
        """Sensing was lost: no instance goes on over it."""
        self.current = None
