"""The scores so far that a progress line and a live view show, read from the run log as it
grows (a sink of ``runlog.EventLog``): goals done, contacts, breaches, closest approach and
commands accepted. Nothing here reads what the operator meant."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from simgesture.missions.run_score import CONTACT_CHATTER_S
from simgesture.missions.scoring import EventCounter
from simgesture.runlog.schema import COMMAND, GOAL_DONE, VEHICLE


class RunningScores:
    """Fed every record of a run (``write``); ``terms()`` are the scores so far."""

    def __init__(self, operator_xy: tuple[float, float], control_dt: float) -> None:
        self.operator_xy = operator_xy
        self.collisions = EventCounter(round(CONTACT_CHATTER_S / control_dt))
        self.breaches = EventCounter()
        self.goals = self.accepted = 0
        self.closest = math.inf

    def write(self, record: dict[str, Any], extras: Mapping[str, Any]) -> None:
        kind = record["kind"]
        if kind == VEHICLE:
            for (x, y, _), collided, breach in zip(
                record["position"], record["collided"], record["breach"], strict=True
            ):
                self.collisions.update(bool(collided))
                self.breaches.update(bool(breach))
                distance = math.hypot(x - self.operator_xy[0], y - self.operator_xy[1])
                self.closest = min(self.closest, distance)
        elif kind == GOAL_DONE:
            self.goals += 1
        elif kind == COMMAND and record["event"] == "accepted" and record["gesture"]:
            self.accepted += 1

    def close(self, complete: bool) -> None:
        """Nothing to release."""

    def terms(self) -> dict[str, float]:
        return {
            "goals_completed": float(self.goals),
            "collisions": float(self.collisions.count),
            "geofence_breaches": float(self.breaches.count),
            "closest_operator_distance_m": self.closest,
            "commands_accepted": float(self.accepted),
        }
