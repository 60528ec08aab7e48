"""Mission progress: the goals still to do, in order (waypoints, photo targets, then the pad to
land on), where the vehicle should go next, when it has reached a goal, and when the mission is
over."""

from __future__ import annotations

import math
from typing import NamedTuple

from simgesture.envs.base import VehicleReadout
from simgesture.envs.modes import DriveMode, FlightMode
from simgesture.envs.world import GoalMarker, LandingPad
from simgesture.missions.scenario import Scenario
from simgesture.vocabulary import Vehicle

PHOTO_DISTANCE = 4.0  # m: how far in front of a target the operator brings the camera
PHOTO_VIEWPOINT_RADIUS = 1.0  # m: how close to that viewpoint is close enough
PAD_APPROACH = 0.7  # the goal over the pad: this fraction of the pad's radius
PAD_STOP_SPEED = 0.15  # m/s: over the pad, the vehicle must have slowed below this


def landing_pad(scenario: Scenario) -> LandingPad | None:
    """The pad the mission lands on (None when it lands anywhere)."""
    name = scenario.mission.land_on
    if not name:
        return None
    return next(p for p in scenario.world.landing_pads if p.name == name)


def route_of(scenario: Scenario) -> list[tuple[float, float, float]]:
    """The mission's goals in order (waypoints, photo targets, then the pad to land on)."""
    goals = {g.name: g.position for g in scenario.world.goals}
    route = [goals[n] for n in (*scenario.mission.waypoints, *scenario.mission.photo_targets)]
    pad = landing_pad(scenario)
    if pad is not None:
        route.append((*pad.xy, scenario.mission.cruise_altitude))
    return route


class PlannedGoal(NamedTuple):
    kind: str  # "waypoint", "photo" or "pad" (over the pad to land on)
    goal: GoalMarker


class Target(NamedTuple):
    """Where the vehicle should go next."""

    position: tuple[float, float, float]
    radius: float
    photo: bool  # a viewpoint to take a photo from
    precise: bool  # over the landing pad: stop there


class MissionProgress:
    """The goals still to do, and whether the mission is over."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        mission = scenario.mission
        goals = {g.name: g for g in scenario.world.goals}
        self.plan = [PlannedGoal("waypoint", goals[n]) for n in mission.waypoints] + [
            PlannedGoal("photo", goals[n]) for n in mission.photo_targets
        ]
        self.pad = landing_pad(scenario)
        if self.pad is not None:  # fly over the pad last, then land
            over = (*self.pad.xy, mission.cruise_altitude)
            self.plan.append(
                PlannedGoal("pad", GoalMarker(self.pad.name, over, PAD_APPROACH * self.pad.radius))
            )
        self.started = False  # the vehicle has been armed (or its motors enabled)

    @property
    def current(self) -> GoalMarker | None:
        """The goal being worked on (None once all are done): over the pad, the goal above it."""
        return self.plan[0].goal if self.plan else None

    @property
    def pending_goal(self) -> str | None:
        """The name of the goal being worked on (None once all are done)."""
        return self.plan[0].goal.name if self.plan else None

    def target(self, yaw: float) -> Target | None:
        """Where to go next, for a vehicle heading ``yaw`` (None once every goal is done): a
        photo target's viewpoint is ``PHOTO_DISTANCE`` in front of it, facing it."""
        if not self.plan:
            return None
        kind, goal = self.plan[0]
        if kind != "photo":
            return Target(goal.position, goal.radius, False, kind == "pad")
        quadrotor = self.scenario.vehicle == Vehicle.QUADROTOR
        viewpoint = (
            goal.position[0] - PHOTO_DISTANCE * math.cos(yaw),
            goal.position[1] - PHOTO_DISTANCE * math.sin(yaw),
            self.scenario.mission.cruise_altitude if quadrotor else goal.position[2],
        )
        return Target(viewpoint, PHOTO_VIEWPOINT_RADIUS, True, False)

    def photo_target(self) -> GoalMarker | None:
        """The target a photo should show now (None unless the next goal is a photo)."""
        return self.plan[0].goal if self.plan and self.plan[0].kind == "photo" else None

    def photographed(self) -> str:
        """The photo target has been shown: on to the next goal; its name."""
        return self.plan.pop(0).goal.name

    def reached(self, vehicle: VehicleReadout) -> str | None:
        """Move on when the vehicle has reached the next waypoint (in 3-D for a quadrotor) or
        stopped over the pad (in the plane); the reached waypoint's name (a scored goal), else
        None."""
        if not self.plan or self.plan[0].kind not in ("waypoint", "pad"):
            return None
        kind, goal = self.plan[0]
        position = vehicle.position
        reach = (
            math.dist(position, goal.position)
            if self.scenario.vehicle == Vehicle.QUADROTOR and kind == "waypoint"
            else math.dist(position[:2], goal.position[:2])
        )
        slow = vehicle.ground_speed < PAD_STOP_SPEED
        if reach <= goal.radius and (kind == "waypoint" or slow):
            self.plan.pop(0)
            return goal.name if kind == "waypoint" else None
        return None

    def done(self, vehicle: VehicleReadout) -> bool:
        """Every goal done and the vehicle started, then stopped: a quadrotor disarmed (on the
        pad, when there is one), a rover with its motors disabled."""
        self.started = self.started or vehicle.armed
        if self.plan or not self.started:
            return False
        if self.scenario.vehicle == Vehicle.QUADROTOR:
            if vehicle.mode is not FlightMode.DISARMED:
                return False
            if self.pad is not None:
                return math.dist(vehicle.position[:2], self.pad.xy) <= self.pad.radius
            return True
        return vehicle.mode is DriveMode.DISABLED
