"""``simgesture bench study``: study runs per minute with 1 and with N workers, and the speed-up.

The same sweep (shipped scenarios × conditions × seeds, nothing recorded) runs once per worker
count in a fresh folder; the times include starting the worker processes, as a real study's
do. Target: at least 1.7× with 2 workers on a 2-core machine.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from simgesture.paths import scenario_path
from simgesture.study.plan import StudySpec, parse_conditions, scenario_files
from simgesture.study.runner import run_study


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    spec = StudySpec(
        scenario_files([scenario_path(f"{n}.toml") for n in args.scenarios]),
        parse_conditions(args.conditions),
        tuple(range(args.operators)),
        "none",
    )
    runs = len(spec.runs())
    print(
        f"{runs} runs ({len(spec.scenarios)} scenarios x {len(spec.conditions)} conditions "
        f"x {args.operators} operators), backend {args.backend}"
    )
    baseline = None
    for workers in args.workers:
        with tempfile.TemporaryDirectory() as folder:
            started = time.perf_counter()
            run_study(spec, Path(folder), workers, args.backend, progress=False)
            seconds = time.perf_counter() - started
        baseline = baseline or seconds
        print(
            f"{workers} worker(s): {seconds:6.1f} s, {60 * runs / seconds:5.1f} runs/min, "
            f"speed-up {baseline / seconds:4.2f}x"
        )
