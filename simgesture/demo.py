"""The interim main job: a scripted velocity profile flown and driven headless, reported."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from simgesture.envs.base import VehicleEnv
from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv
from simgesture.envs.world import BoxObstacle, Geofence, GoalMarker, World
from simgesture.vocabulary import Vehicle

DEMO_WORLD = World(
    arena_half_size=8.0,
    boxes=(BoxObstacle("crate", (4.0, 2.5, 0.4), (0.4, 0.4, 0.4)),),
    goals=(GoalMarker("corner", (2.0, 2.0, 1.5), 0.3),),
    geofence=Geofence((-6.0, -6.0, 0.0), (6.0, 6.0, 4.0)),
)


@dataclass(frozen=True)
class Leg:
    """One segment of the script: hold ``action`` for ``seconds``."""

    label: str
    action: tuple[float, ...]
    seconds: float


QUADROTOR_SCRIPT = (
    Leg("forward 1 m/s", (1.0, 0.0, 0.0, 0.0), 2.0),
    Leg("left 1 m/s", (0.0, 1.0, 0.0, 0.0), 2.0),
    Leg("climb 0.5 m/s", (0.0, 0.0, 0.5, 0.0), 2.0),
    Leg("yaw 0.5 rad/s", (0.0, 0.0, 0.0, 0.5), 3.0),
    Leg("hold", (0.0, 0.0, 0.0, 0.0), 2.0),
)
ROVER_SCRIPT = (
    Leg("forward 0.5 m/s", (0.5, 0.0), 4.0),
    Leg("turn 1 rad/s", (0.0, 1.0), 1.6),
    Leg("arc", (0.5, 0.5), 3.0),
    Leg("stop", (0.0, 0.0), 1.0),
)


def _run_legs(env: VehicleEnv, legs: tuple[Leg, ...], report: list[str]) -> None:
    for leg in legs:
        steps = round(leg.seconds / env.control_dt)
        speeds = []
        for _ in range(steps):
            obs, _, terminated, _, info = env.step(np.array(leg.action))
            speeds.append(float(np.linalg.norm(obs[7:10])))
            if terminated:
                reason = info["diverged"] or info["crashed"]
                report.append(f"  {leg.label}: episode ended ({reason})")
                return
        x, y, z = obs[:3]
        yaw = math.degrees(2 * math.atan2(obs[6], obs[3]))
        flags = ", ".join(k for k in ("collided", "geofence_breach") if info[k]) or "ok"
        report.append(f"  {leg.label:16s} {leg.seconds:4.1f} s -> at ({x:5.2f}, {y:5.2f}, "
                      f"{z:4.2f}) m, heading {yaw:6.1f} deg, final speed {speeds[-1]:4.2f} m/s "
                      f"[{flags}]")


def _snapshot(env: VehicleEnv, out: Path | None, name: str) -> None:
    if out is None:
        return
    import imageio.v3 as iio

    out.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out / f"{name}_chase.png", env.chase_image())
    iio.imwrite(out / f"{name}_onboard.png", env.onboard_image())


def run_demo(out: str | None = None, seed: int = 0) -> list[str]:
    """Fly the quadrotor (arm, take off, script, land, disarm) and drive the rover; print it."""
    out_dir = Path(out) if out else None
    report = ["quadrotor:"]
    quad = QuadrotorEnv(world=DEMO_WORLD)
    quad.reset(seed=seed)
    quad.arm()
    quad.takeoff(1.5)
    steps = 0
    while quad.mode.name != "FLYING" and steps < 1000:
        obs, *_ = quad.step(np.zeros(4))
        steps += 1
    report.append(f"  armed and took off to {obs[2]:.2f} m in {steps * quad.control_dt:.1f} s")
    _run_legs(quad, QUADROTOR_SCRIPT, report)
    _snapshot(quad, out_dir, Vehicle.QUADROTOR)
    quad.land()
    steps = 0
    while quad.mode.name != "LANDED" and steps < 2000:
        obs, *_ = quad.step(np.zeros(4))
        steps += 1
    report.append(f"  landed in {steps * quad.control_dt:.1f} s at z = {obs[2]:.3f} m; "
                  f"disarmed: {quad.disarm()}")
    quad.close()

    report.append("rover:")
    rover = RoverEnv(world=DEMO_WORLD)
    rover.reset(seed=seed)
    rover.enable_motors()
    _run_legs(rover, ROVER_SCRIPT, report)
    _snapshot(rover, out_dir, Vehicle.ROVER)
    rover.close()
    if out_dir is not None:
        report.append(f"snapshots written to {out_dir}/")
    print("\n".join(report))
    return report
