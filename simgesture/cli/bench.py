"""``simgesture bench TARGET``: run one benchmark and print its figures."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def _bench(args: argparse.Namespace) -> int:
    from simgesture.benchmarks import enrolment, envs, mission, recognizer, study, synth

    benches: dict[str, Callable[[list[str]], object]] = {
        "envs": envs.main,
        "enrolment": enrolment.main,
        "synth": synth.main,
        "recognizer": recognizer.main,
        "mission": mission.main,
        "study": study.main,
    }
    benches[args.target](args.rest)
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's subcommands to ``commands``."""
    bench = commands.add_parser("bench", help="run a benchmark and print its figures")
    bench.add_argument(
        "target",
        choices=["envs", "synth", "recognizer", "mission", "study", "enrolment"],
        help="what to measure",
    )
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options of that benchmark")
    bench.set_defaults(handler=_bench)
