"""``simgesture bench study``: missions per minute of a study, today's default path against the
path it replaced, in the same run.

The same sweep (shipped scenarios × conditions × operators, keeping failures' recordings, as
``simgesture study`` does by default) runs twice in fresh folders on the same workers: as
before (the checkpoint in torch, every run recorded and the successes' recordings deleted) and
as now (the checkpoint's graph in onnxruntime; runs flown unrecorded and a failure's
recording exported from its log). The times include starting the worker processes, as a real
study's do. The two must give the same rows (wall time and the log's digest aside: the log
holds the wall time and the engine), and the bench says whether they do. Since the one
GRU implementation, torch at batch 1 is about 1.35x slower than the scripted recurrence the
path before ran (docs/results.md): the ratio printed is against torch as it is now.

Target: the six shipped scenarios × 10 operators × {model, oracle} at least 4x the missions
per minute of the path before, on the same two cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

from simgesture.paths import scenario_path
from simgesture.study.plan import StudySpec, parse_conditions, scenario_files
from simgesture.study.runner import run_study

PATHS = {
    "before": {"inference": "torch", "export_failures": False},
    "now": {},
}


def run(args: argparse.Namespace) -> None:
    """The bench, with ``arguments.BENCHMARKS``' options."""
    spec = StudySpec(
        scenario_files([scenario_path(f"{n}.toml") for n in args.scenarios]),
        parse_conditions(args.conditions),
        tuple(range(args.seed_offset, args.seed_offset + args.operators)),
        "failures",
    )
    workers = args.workers or os.cpu_count() or 1
    runs = len(spec.runs())
    print(
        f"{runs} runs ({len(spec.scenarios)} scenarios x {len(spec.conditions)} conditions "
        f"x {args.operators} operators from {args.seed_offset}), {workers} worker(s), "
        f"backend {args.backend}"
    )
    rates, rows = {}, {}
    for name, changes in PATHS.items():
        with tempfile.TemporaryDirectory() as folder:
            started = time.perf_counter()
            table = run_study(
                dataclasses.replace(spec, **changes),
                Path(folder),
                workers,
                args.backend,
                progress=False,
            )
            seconds = time.perf_counter() - started
        rates[name] = 60 * runs / seconds
        rows[name] = {
            key: {
                c: v for c, v in row.items() if c not in ("wall_time_s", "recording", "log_digest")
            }
            for key, row in table.rows.items()
        }
        print(f"{name:>7s}: {seconds:6.1f} s, {rates[name]:5.1f} missions/min", flush=True)
    same = "the same rows" if rows["before"] == rows["now"] else "DIFFERENT rows"
    print(f"now / before: {rates['now'] / rates['before']:.2f}x the missions per minute; {same}")
