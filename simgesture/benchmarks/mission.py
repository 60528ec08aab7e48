"""``simgesture bench mission``: how much faster than real time a mission runs, and where the
time goes (synthesis, recognition, control and physics, recording).

Targets: a 2-minute quadrotor mission with the model recogniser and no camera at least 20x
faster than real time on one core; with the onboard camera at 5 frames/s (320x240) at least 4x.
Writing the run log to its file costs at most 5 % of a mission's wall time against keeping it
in memory alone: the same unrecorded mission, both ways in turn, ``--log-repeats`` times each
(the least of each counts).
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
    out: Path | None,
    inference: str = DEFAULT_ENGINE,
    record: bool = True,
) -> tuple[float, float, dict[str, float]]:
    """One mission: (sim s, wall s, seconds per stage). ``out`` None: the run log is kept in
    memory only (nothing written); else its file, and with ``record`` the recording, go there."""
    scenario = load_scenario(scenario_path(f"{scenario_name}.toml"))
    scenario = dataclasses.replace(scenario, time_limit_s=seconds)
    options = RunOptions(
        recognizer=recognizer,
        out=out,
        camera_fps=camera_fps,
        inference=inference,
        record=record and out is not None,
    )
    episode = Episode(scenario, options)
    started = time.perf_counter()
    score = episode.run()
    episode.log.close()
    wall = time.perf_counter() - started
    episode.env.close()
    return score.sim_time_s, wall, episode.timings


def log_sink_cost(args: argparse.Namespace, folder: Path) -> None:
    """The same unrecorded mission with its log in memory and in its file, in turn."""
    walls: dict[str, list[float]] = {"memory": [], "file": []}
    for repeat in range(args.log_repeats):
        for sink in walls:
            out = None if sink == "memory" else folder / f"log-{repeat}"
            _, wall, _ = run_case(
                args.scenario, args.recognizer, 0.0, args.seconds, out, args.inference[-1], False
            )
            walls[sink].append(wall)
    memory, file = min(walls["memory"]), min(walls["file"])
    size = max(p.stat().st_size for p in folder.glob("log-*/events.jsonl"))
    print(
        f"run log ({args.inference[-1]}, no recording, least of {args.log_repeats}): in memory "
        f"{memory:.2f} s, to its file {file:.2f} s: {100 * (file / memory - 1):+.1f} % "
        f"(target at most +5 %); the file {size / 1e6:.1f} MB"
    )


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
        log_sink_cost(args, Path(folder))
    if len(args.inference) == 2:
        first, second = args.inference
        for fps in (0.0, 5.0):
            label = "no camera" if fps == 0 else f"camera at {fps:g} fps"
            ratio = walls[first, fps] / walls[second, fps]
            print(f"{label}: {second} {ratio:.2f}x faster than {first}")
