"""The loop's own word that it does not understand its operator, from what the system
observes alone: never which gesture was performed (``missions.understanding`` is the
diagnostic of the score that reads that).

It fires (``NotUnderstoodAlert.update``, every hop) when either:

- **gesturing, not understood**: for ``GESTURING_WINDOW_S`` no command was accepted while at
  least ``GESTURING_SHARE`` of the windows showed a gesture (their top class not Null): the
  person keeps moving their arms like a gesture and nothing comes of it;
- **stalled**: no command was accepted for ``STALLED_S`` while a goal of the mission is
  pending.

Once fired, it fires again only after a command has been accepted. The thresholds were chosen
on tuning operators 200–209 (``docs/closed-loop.md``); a mission whose operator is meant to
rest for long while a goal is pending (a long watch) would want another ``STALLED_S``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

GESTURING_WINDOW_S = 15.0
GESTURING_SHARE = 0.6
STALLED_S = 40.0


@dataclass(frozen=True)
class Alert:
    time: float
    reason: str


class NotUnderstoodAlert:
    """Fed each hop: whether its window showed a gesture, whether a command was accepted,
    whether a goal is pending."""

    def __init__(self) -> None:
        self._shown: deque[tuple[float, bool]] = deque()
        self._last_accepted = 0.0
        self._armed = True

    def update(self, t: float, shown: bool, accepted: bool, goal_pending: bool) -> Alert | None:
        """The hop at ``t``; the alert when it fires now."""
        if accepted:
            self._last_accepted, self._armed = t, True
        self._shown.append((t, shown))
        while self._shown and self._shown[0][0] <= t - GESTURING_WINDOW_S:
            self._shown.popleft()
        quiet = t - self._last_accepted
        if not self._armed:
            return None
        share = sum(s for _, s in self._shown) / len(self._shown)
        if t >= GESTURING_WINDOW_S and quiet >= GESTURING_WINDOW_S and share >= GESTURING_SHARE:
            reason = (
                f"gesturing, not understood: {100 * share:.0f} % of the windows showed a "
                f"gesture and no command was accepted for {quiet:.0f} s"
            )
        elif goal_pending and quiet >= STALLED_S:
            reason = f"stalled: no command accepted for {math.floor(quiet):.0f} s, a goal pending"
        else:
            return None
        self._armed = False
        return Alert(t, reason)
