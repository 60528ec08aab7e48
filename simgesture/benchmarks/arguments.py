"""The options of each benchmark, defined without loading the benchmark (nor torch, nor
MuJoCo), so that ``simgesture bench TARGET --help`` and a usage error are instant. Each
benchmark module has a ``run(args)``; ``simgesture bench`` registers one subcommand per entry
of ``BENCHMARKS``."""

from __future__ import annotations

import argparse
import ast
import importlib.util
import math
from collections.abc import Callable
from pathlib import Path

from simgesture.recognition.deploy.engines import DEFAULT_ENGINE, ENGINES, TORCH


def positive_int(text: str) -> int:
    """An argparse type: a whole number at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def positive_number(text: str) -> float:
    """An argparse type: a finite number above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number above 0, got {value!r}")
    return value


def _envs(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=positive_int, default=20_000, help="env steps per repeat")
    parser.add_argument("--repeats", type=positive_int, default=5, help="repeats (best counts)")


def _synth(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sessions", type=positive_int, default=3, help="sessions to time")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sessions drawn")


def _enrolment(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--operators", type=positive_int, default=3, help="operators per vehicle")
    parser.add_argument("--seed", type=int, default=600, help="the first operator")


def _mission(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default="quadrotor_corridor", help="a shipped scenario")
    parser.add_argument("--recognizer", default="model", help="the recogniser, as run spells it")
    parser.add_argument(
        "--seconds", type=positive_number, default=120.0, help="simulated seconds at most"
    )
    parser.add_argument(
        "--inference",
        choices=ENGINES,
        nargs="+",
        default=[TORCH, DEFAULT_ENGINE],
        help="what runs a model checkpoint, each timed in turn (torch: the path before)",
    )
    parser.add_argument(
        "--log-repeats",
        type=positive_int,
        default=3,
        help="missions per sink timing the run log's file against memory",
    )


SHIPPED = (
    "quadrotor_corridor",
    "quadrotor_emergency",
    "quadrotor_inspection",
    "quadrotor_waypoints",
    "rover_delivery",
    "rover_slalom",
)


def _study(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenarios", nargs="+", default=list(SHIPPED), help="shipped scenarios")
    parser.add_argument(
        "--conditions", default="model,oracle", help="conditions, as study spells them"
    )
    parser.add_argument("--operators", type=positive_int, default=10, help="operators per cell")
    parser.add_argument("--seed-offset", type=int, default=0, help="the first operator")
    parser.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        help="worker processes (default: one per core of this machine)",
    )
    parser.add_argument(
        "--backend", choices=["local", "ray"], default="local", help="where the runs execute"
    )


def _recognizer(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--repeats",
        type=positive_int,
        default=5,
        help="repeats per latency and training figure (best counts)",
    )
    parser.add_argument(
        "--epoch-windows",
        type=positive_int,
        default=320,
        help="training windows per epoch for the epoch time (320: 10 batches)",
    )
    parser.add_argument("--configs", default="compact,paper", help="comma-separated named configs")
    parser.add_argument(
        "--fusion", default="llr", choices=["llr", "attention"], help="the fusion benchmarked"
    )
    parser.add_argument(
        "--train-threads",
        type=int,
        default=0,
        help="torch threads for training; 0: torch's default in this process",
    )
    parser.add_argument(
        "--warmup", type=int, default=20, help="warm-up calls per latency mode (at least 20)"
    )
    parser.add_argument(
        "--batches", type=positive_int, default=5, help="batches of calls per repeat"
    )
    parser.add_argument(
        "--batch-seconds",
        type=positive_number,
        default=0.1,
        help="target length of a batch of latency calls",
    )
    parser.add_argument("--train-warmup", type=int, default=2, help="warm-up training steps")
    parser.add_argument(
        "--train-steps", type=positive_int, default=5, help="training steps per repeat"
    )
    parser.add_argument(
        "--slow-step",
        type=float,
        default=1.0,
        help="a first training step slower than this (s) gets 1 step a repeat, at most 2 repeats",
    )
    parser.add_argument(
        "--no-onnx",
        action="store_true",
        help="skip exporting each config to ONNX and timing it in onnxruntime",
    )
    parser.add_argument(
        "--no-schedules",
        action="store_true",
        help="skip the real-training comparison of the schedules (minutes)",
    )
    parser.add_argument(
        "--paper-epochs",
        type=positive_int,
        default=None,
        help="cap the paper schedule's epochs (default: its own, 150)",
    )


BENCHMARKS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None]]] = {
    "envs": ("env steps/s and real-time factor", _envs),
    "synth": ("seconds to synthesise a session", _synth),
    "recognizer": ("size, FLOPs, latency and training time of the recogniser", _recognizer),
    "mission": ("a mission's speed against real time, split by stage", _mission),
    "study": ("a study's missions per minute, as before and now", _study),
    "enrolment": ("CPU seconds to enrol an operator", _enrolment),
}


def description(target: str) -> str:
    """The benchmark module's docstring, read from its source without importing it."""
    spec = importlib.util.find_spec(f"simgesture.benchmarks.{target}")
    if spec is None or spec.origin is None:
        return ""
    return ast.get_docstring(ast.parse(Path(spec.origin).read_text())) or ""
