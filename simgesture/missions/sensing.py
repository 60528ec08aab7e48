"""What a run's sensing did, hop by hop: each stream's change of state as a log event, the
losses of usable sensing and their time, and the commands decided from a stream that was not
live (an invariant of ``recognition.online``: always 0, counted so a run proves it)."""

from __future__ import annotations

from typing import Any

from simgesture.recognition.decisions.liveness import Liveness
from simgesture.recognition.decisions.online import OnlineRecognizer
from simgesture.recognition.decisions.rules import Decision
from simgesture.teleop.commander import Event

SENSOR = "sensor"  # the log events' kind


class SensingTally:
    def __init__(self) -> None:
        self.changes = 0
        self.losses = 0
        self.lost_s = 0.0
        self.stale_commands = 0
        self._last_t: float | None = None
        self._lost = False

    def hop(self, t: float, recognizer: OnlineRecognizer, decision: Decision) -> list[Event]:
        """The log events of this hop's changes; tallies the rest."""
        first = self._last_t is None
        if first:  # the starting state: only what is not delivering is news
            states = recognizer.liveness.states
            events = [
                Event(t, SENSOR, "", state.value, f"{stream} {state.value} at the start")
                for stream, state in states.items()
                if state is not Liveness.LIVE
            ]
        else:
            events = [Event(t, SENSOR, "", c.state.value, c.describe()) for c in recognizer.changes]
        self.changes += len(events)
        lost = recognizer.sensing_lost is not None
        if lost and not self._lost:
            self.losses += 1
        if lost and not first:
            self.lost_s += t - self._last_t
        self._lost, self._last_t = lost, t
        verdict = decision.verdict
        if decision.gesture is not None and verdict is not None:
            states = recognizer.liveness.states
            if any(states.get(s) is not Liveness.LIVE for s in verdict.streams):
                self.stale_commands += 1
        return events

    def terms(self) -> dict[str, Any]:
        """The score's sensing terms."""
        return {
            "sensor_changes": self.changes,
            "sensing_losses": self.losses,
            "sensing_lost_s": round(self.lost_s, 3),
            "stale_commands": self.stale_commands,
        }
