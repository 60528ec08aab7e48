"""``simgesture bench mission``: how much faster than real time a mission runs, and where the
time goes (synthesis, recognition, control and physics, recording).

Targets: a 2-minute quadrotor mission with the model recogniser and no camera at least 20x
faster than real time on one core; with the onboard camera at 5 frames/s (320x240) at least 4x.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from simgesture.missions.episode import Episode
from simgesture.missions.options import RunOptions
from simgesture.missions.scenario import load_scenario
from simgesture.paths import scenario_path
from simgesture.recognition.deploy.engines import DEFAULT_ENGINE
from simgesture.recognition.deploy.threads import use_mission_threads


def run_case(
    scenario_name: str,
    recognizer: str,
    camera_fps: float,
    seconds: float,
    out: Path,
    inference: str = DEFAULT_ENGINE,
) -> tuple[float, float, dict[str, float]]:
    scenario = load_scenario(scenario_path(f"{scenario_name}.toml"))
    scenario = dataclasses.replace(scenario, time_limit_s=seconds)
    options = RunOptions(recognizer=recognizer, out=out, camera_fps=camera_fps, inference=inference)
    episode = Episode(scenario, options)
    started = time.perf_counter()
    score = episode.run()
    episode.recording.close(episode.source.time, episode.source)
    wall = time.perf_counter() - started
    return score.sim_time_s, wall, episode.timings


STAGES = ("synthesis", "recognition", "control_and_physics", "recording", "operator")


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    use_mission_threads()  # one core, as the target says
    print(
        f"{args.scenario}, recognizer {args.recognizer} on {' and '.join(args.inference)}, up "
        f"to {args.seconds:.0f} s of simulation, one thread"
    )
    print(
        f"{'engine':>12s} {'camera':>8s} {'sim s':>7s} {'wall s':>7s} {'x real time':>11s}  "
        "synthesis / recognition / control+physics / recording / operator (s)"
    )
    walls: dict[tuple[str, float], float] = {}
    with tempfile.TemporaryDirectory() as folder:
        for fps in (0.0, 5.0):
            for engine in args.inference:
                sim, wall, split = run_case(
                    args.scenario,
                    args.recognizer,
                    fps,
                    args.seconds,
                    Path(folder) / f"{engine}-fps{fps:g}",
                    engine,
                )
                walls[engine, fps] = wall
                parts = " / ".join(f"{split[k]:.2f}" for k in STAGES)
                label = "none" if fps == 0 else f"{fps:g} fps"
                print(
                    f"{engine:>12s} {label:>8s} {sim:7.1f} {wall:7.2f} {sim / wall:10.1f}x  {parts}"
                )
    if len(args.inference) == 2:
        first, second = args.inference
        for fps in (0.0, 5.0):
            label = "no camera" if fps == 0 else f"camera at {fps:g} fps"
            ratio = walls[first, fps] / walls[second, fps]
            print(f"{label}: {second} {ratio:.2f}x faster than {first}")
