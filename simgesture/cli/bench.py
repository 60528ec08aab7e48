"""``simgesture bench TARGET``: run one benchmark and print its figures."""

from __future__ import annotations

import argparse
import importlib

from simgesture.benchmarks.arguments import BENCHMARKS, description, positive_int
from simgesture.cli.common import HelpWithDefaults, add_renamed


class _BenchHelp(HelpWithDefaults, argparse.RawDescriptionHelpFormatter):
    """Defaults shown, and the benchmark's docstring kept as it is laid out (its lists)."""


def _bench(args: argparse.Namespace) -> int:
    importlib.import_module(f"simgesture.benchmarks.{args.target}").run(args)
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``bench`` and one subcommand of it per benchmark to ``commands``."""
    bench = commands.add_parser("bench", help="run a benchmark and print its figures")
    targets = bench.add_subparsers(
        dest="target", required=True, metavar="TARGET", help="what to measure"
    )
    for target, (summary, add_arguments) in BENCHMARKS.items():
        parser = targets.add_parser(
            target, help=summary, description=description(target), formatter_class=_BenchHelp
        )
        add_arguments(parser)
        parser.set_defaults(handler=_bench)
    add_renamed(targets.choices["study"], "--seeds", "--operators", positive_int)
