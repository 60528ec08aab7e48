"""The geofence holds in closed loop: the commander's set-points, flown by the real envs at full
speed into every face and corner, never take the vehicle out of it."""

import math

import numpy as np
import pytest

from simgesture.envs.modes import FlightMode
from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv
from simgesture.envs.world import Geofence, World
from simgesture.teleop.commander import Commander, CommanderSettings, Policy, VehicleState
from simgesture.vocabulary import Gesture

HALF = 2.5  # m, the fence's half-width around the start
FENCES = {
    "quadrotor": Geofence((-HALF, -HALF, 1.0), (HALF, HALF, 3.0)),  # floor above
    "rover": Geofence((-HALF, -HALF, -1.0), (HALF, HALF, 1.0)),
}  # min_altitude
START_Z = 2.0
REFRESH_S = 0.5  # a momentary motion, recognised again this often
HEADINGS = [k * math.pi / 4 for k in range(8)]  # faces and the diagonals into corners


def drive_at_fence(
    vehicle: str, gesture: Gesture, yaw: float, policy: Policy, seconds: float = 9.0
) -> tuple[int, float]:
    """Perform ``gesture`` for ``seconds`` from the fence's centre, heading ``yaw``; return
    the steps spent outside the fence and the closest the vehicle came to a face (m)."""
    quad, fence = vehicle == "quadrotor", FENCES[vehicle]
    env = (QuadrotorEnv if quad else RoverEnv)(world=World(geofence=fence))
    start = {"yaw": yaw, "z": START_Z} if quad else {"yaw": yaw}
    env.reset(seed=0, options={"start_mode": "hover" if quad else "enabled", "start": start})
    commander = Commander(vehicle, CommanderSettings(policy=policy), geofence=fence)
    dt = env.control_dt
    refresh = round(REFRESH_S / dt)
    breaches, closest = 0, math.inf
    axes = 3 if quad else 2
    for step in range(round(seconds / dt)):
        t = step * dt
        state = VehicleState.of(env.readout())
        if step % refresh == 0:
            commander.on_gesture(t, gesture, state, repeat=step > 0)
        commander.tick(t, state, t, None)
        _, _, terminated, _, info = env.step(np.array(commander.setpoint(state, dt)))
        assert not terminated
        breaches += info["geofence_breach"]
        position = env.readout().position
        closest = min(
            closest,
            *(min(position[i] - fence.lower[i], fence.upper[i] - position[i]) for i in range(axes)),
        )
    env.close()
    return breaches, closest


CASES = (
    [("quadrotor", Gesture.STRAIGHT, yaw) for yaw in HEADINGS]
    + [
        ("quadrotor", Gesture.LEFT, 0.0),
        ("quadrotor", Gesture.RIGHT, math.pi / 4),
        ("quadrotor", Gesture.UP, 0.0),
        ("quadrotor", Gesture.DOWN, 0.0),
    ]
    + [("rover", Gesture.STRAIGHT, yaw) for yaw in HEADINGS]
)


@pytest.mark.parametrize("policy", [Policy.MOMENTARY, Policy.LATCHED], ids=lambda p: p.value)
@pytest.mark.parametrize(
    ("vehicle", "gesture", "yaw"),
    CASES,
    ids=[f"{v}-{g.name.lower()}-{round(math.degrees(y))}" for v, g, y in CASES],
)
def test_full_speed_at_the_fence_never_breaches_it(vehicle, gesture, yaw, policy):
    breaches, closest = drive_at_fence(vehicle, gesture, yaw, policy)
    assert breaches == 0
    assert closest < 0.7  # it did get to the fence: the clamp stopped it, not the clock


def settled_speed(x: float, vx: float = 0.0) -> float:
    """The forward set-point a commander settles to at ``x`` (heading +x) moving at ``vx``."""
    fence = Geofence((-20.0, -20.0, 0.0), (20.0, 20.0, 10.0))
    c = Commander("quadrotor", CommanderSettings(policy=Policy.LATCHED), geofence=fence)
    state = VehicleState((x, 0.0, 1.5), 0.0, FlightMode.FLYING, True, True, (vx, 0.0, 0.0))
    c.on_gesture(0.0, Gesture.STRAIGHT, state)
    for _ in range(300):
        action = c.setpoint(state, 0.01)
    return action[0]


def test_the_fence_clamp_bites_only_near_the_fence():
    cruise = CommanderSettings().cruise_speed
    assert settled_speed(17.5, cruise) == pytest.approx(cruise)  # 2.5 m away: full speed
    assert 0.0 < settled_speed(19.0) < cruise  # close: slower
    assert settled_speed(19.0, cruise) < settled_speed(19.0)  # slower still when moving fast
    assert settled_speed(19.6) == 0.0  # inside the margin: no outward motion
