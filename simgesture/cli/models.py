"""``simgesture sensors`` and ``simgesture info``: what a checkpoint can decide from, and what
it is."""

from __future__ import annotations

import argparse
import sys

from simgesture.cli.common import HelpWithDefaults, add_participants_argument
from simgesture.cli.reading import read_dataset


def _sensors(args: argparse.Namespace) -> int:
    from simgesture.recognition.data.windows import Windows
    from simgesture.recognition.model.checkpoint import Recognizer
    from simgesture.recognition.model.device_subsets import (
        INFO_KEY,
        MIN_SUBSET_ACCURACY,
        subset_info,
    )
    from simgesture.recognition.training.folds import dataset_windows, select_participants

    recognizer = Recognizer.load(args.checkpoint)
    dataset = read_dataset(args.data)
    dataset = select_participants(dataset, args.participants)
    windows = Windows.concatenate(
        list(dataset_windows(dataset, recognizer.stream_ids, recognizer.window).values())
    )
    who = ",".join(sorted({s.participant for s in dataset.sessions}))
    print(f"{'accuracy':>8s}  usable  devices ({len(windows)} windows of {who})")
    info = subset_info(
        recognizer,
        windows,
        list(dataset.manifest.classes),
        f"{args.data}: {who}",
        lambda subset, accuracy: print(
            f"{accuracy:8.3f}  {'yes' if accuracy >= MIN_SUBSET_ACCURACY else 'no':6s}  {subset}"
        ),
    )
    if args.write:
        recognizer.info = {**recognizer.info, INFO_KEY: info}
        recognizer.save(args.checkpoint)
        print(f"written into {args.checkpoint} (info[{INFO_KEY!r}])", file=sys.stderr)
    return 0


def _info(args: argparse.Namespace) -> int:
    from simgesture.recognition.deploy.model_card import describe

    print(describe(args.model))
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's subcommands to ``commands``."""
    sensors = commands.add_parser(
        "sensors",
        help="how well a checkpoint decides from each subset of its devices; which suffice "
        "for a mission to go on deciding when the others are lost",
        formatter_class=HelpWithDefaults,
    )
    sensors.add_argument("checkpoint", help="a recogniser checkpoint (.pt)")
    sensors.add_argument("data", help="dataset folder of people the checkpoint did not train on")
    add_participants_argument(sensors, use="score on")
    sensors.add_argument(
        "--write",
        action="store_true",
        help="keep the figures in the checkpoint (missions use them)",
    )
    sensors.set_defaults(handler=_sensors)

    info = commands.add_parser(
        "info",
        help="what a checkpoint or ONNX graph is, how and from what it was trained",
    )
    info.add_argument("model", help="a recogniser checkpoint (.pt) or exported graph (.onnx)")
    info.set_defaults(handler=_info)
