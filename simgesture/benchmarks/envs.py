"""``simgesture bench envs``: env steps/s, real-time factor, and the env's physics efficiency.

For each env, on the same compiled model in the same run: raw ``mujoco.mj_step`` steps/s
(stepped in C, no Python work per step), env steps/s under a scripted command profile, and the
ratio of physics steps done inside the env per second to raw physics steps per second.
Each figure is the best of several repeats (noise only ever slows a run down).
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Callable

import mujoco
import numpy as np

from simgesture.envs.base import VehicleEnv
from simgesture.envs.quadrotor import QuadrotorEnv
from simgesture.envs.rover import RoverEnv


def _best_rate(run: Callable[[int], None], count: int, repeats: int) -> float:
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        run(count)
        best = max(best, count / (time.perf_counter() - start))
    return best


def _raw_steps_per_second(env: VehicleEnv, count: int, repeats: int) -> float:
    """``mj_step`` in C on the env's model, from the env's current (in-motion) state, with the
    controls held; restarted from that state every 0.1 s so it never drifts into a crash."""
    model = env.model
    start = copy.deepcopy(env.data)
    data = copy.deepcopy(env.data)
    chunk = max(1, round(0.1 / model.opt.timestep))

    def run(n: int) -> None:
        for _ in range(n // chunk):
            mujoco.mj_copyData(data, model, start)
            mujoco.mj_step(model, data, chunk)

    return _best_rate(run, count - count % chunk, repeats)


def _env_steps_per_second(env: VehicleEnv, profile: np.ndarray, count: int, repeats: int) -> float:
    def run(n: int) -> None:
        for i in range(n):
            env.step(profile[i % len(profile)])

    return _best_rate(run, count, repeats)


def _profile(env: VehicleEnv) -> np.ndarray:
    """A 4 s command loop that exercises every action component, within the limits."""
    t = np.arange(400) * env.control_dt
    amplitude = 0.5 * env.action_high
    phases = np.arange(len(amplitude))[:, None]
    return (amplitude[:, None] * np.sin(2 * np.pi * t[None, :] / 4.0 + phases)).T.copy()


def bench_env(
    name: str, env: VehicleEnv, options: dict, steps: int, repeats: int
) -> dict[str, float]:
    env.reset(seed=0, options=options)
    profile = _profile(env)
    for action in profile[:100]:  # get into motion before timing
        env.step(action)
    raw = _raw_steps_per_second(env, steps * env.substeps, repeats)
    env_rate = _env_steps_per_second(env, profile, steps, repeats)
    return {
        "env": name,
        "control_hz": 1.0 / env.control_dt,
        "physics_hz": 1.0 / env.model.opt.timestep,
        "env_steps_per_s": env_rate,
        "real_time_factor": env_rate * env.control_dt,
        "raw_mj_step_per_s": raw,
        "physics_ratio": env_rate * env.substeps / raw,
    }


def run(args: argparse.Namespace) -> list[dict[str, float]]:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    cases = [
        ("simgesture/Quadrotor-v0", QuadrotorEnv(), {"start_mode": "hover"}),
        ("simgesture/Rover-v0", RoverEnv(), {"start_mode": "enabled"}),
    ]
    print(
        f"unwrapped envs, no rendering, one process ({args.steps} steps x best of {args.repeats})"
    )
    header = (
        f"{'env':26s} {'ctrl Hz':>7s} {'phys Hz':>7s} {'env steps/s':>12s} "
        f"{'RTF':>7s} {'raw mj_step/s':>14s} {'physics ratio':>13s}"
    )
    print(header)
    results = []
    for name, env, options in cases:
        r = bench_env(name, env, options, args.steps, args.repeats)
        env.close()
        results.append(r)
        print(
            f"{r['env']:26s} {r['control_hz']:7.0f} {r['physics_hz']:7.0f} "
            f"{r['env_steps_per_s']:12.0f} {r['real_time_factor']:6.0f}x "
            f"{r['raw_mj_step_per_s']:14.0f} {r['physics_ratio']:13.3f}"
        )
    return results
