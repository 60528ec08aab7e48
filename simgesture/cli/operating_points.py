"""``simgesture operating-points CHECKPOINT DATA --out DIR``: choose a checkpoint's per-class
operating points for the loop on a dataset's sessions and draw the trade-off
(``simgesture.recognition.evaluation.tradeoff``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from simgesture.atomic import check_writable
from simgesture.cli.common import add_renamed, add_sessions_argument, names, owned
from simgesture.cli.progress import StatusLine, counted
from simgesture.cli.reading import read_dataset
from simgesture.recognition.decisions.rules import RULES
from simgesture.recognition.decisions.targets import Targets


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture operating-points``."""
    parser = commands.add_parser(
        "operating-points",
        help="choose a checkpoint's per-class operating points for the loop; trade-off PNG",
        description=__doc__,
    )
    parser.add_argument("checkpoint", help="a recogniser checkpoint (.pt)")
    parser.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    parser.add_argument("--out", required=True, help="folder for the JSON and the PNG")
    add_sessions_argument(parser, use="choose on")  # the others are held out
    add_renamed(parser, "--select", "--sessions", names)
    parser.add_argument(
        "--rule",
        choices=RULES,
        default="agreement",
        help="the decision rule to choose the margins for",
    )
    parser.add_argument(
        "--write", default=None, help="save a copy of the checkpoint with these operating points"
    )
    parser.add_argument(
        "--recall", type=float, default=Targets.recall, help="the least recall per class"
    )
    parser.add_argument(
        "--unwanted-per-min",
        type=float,
        default=Targets.unwanted_per_min,
        help="budget of unwanted decisions (false activations and misreadings) per Null "
        "minute, summed over classes",
    )
    parser.add_argument(
        "--dangerous-share",
        type=float,
        default=Targets.dangerous_share,
        help="the share of the unwanted budget the dangerous classes may take",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into --out even when it holds other output: clears it first",
    )
    parser.set_defaults(handler=_operating_points)


def _operating_points(args: argparse.Namespace) -> int:
    from simgesture.recognition.data.selection import session_keys
    from simgesture.recognition.decisions.operating_points import calibration_settings, points_key
    from simgesture.recognition.decisions.replay import hop_scores
    from simgesture.recognition.evaluation.tradeoff import run
    from simgesture.recognition.model.checkpoint import Recognizer

    targets = Targets(args.recall, args.unwanted_per_min, args.dangerous_share)
    if args.write:
        check_writable(args.write, "--write")
    with owned(args, "operating-points", args.out, ignore=("write",)):
        recognizer = Recognizer.load(args.checkpoint)
        dataset = read_dataset(args.data, recognizer=recognizer)
        keys = [s.key for s in dataset.sessions]
        select = session_keys(keys, args.sessions)
        settings = calibration_settings(
            recognizer.info, recognizer.classes, args.rule, recognizer.has_null
        )
        hops = {}
        status = StatusLine()
        for i, session in enumerate(dataset.sessions, start=1):
            status.show(
                counted("classifying every hop: session", i, len(keys), session.key),
                final=i == len(keys),
            )
            hops[session.key] = hop_scores(recognizer, session, dataset.manifest, settings.hop_s)
        status.close()
        report = run(recognizer, hops, select, Path(args.out), settings, targets)
        if args.write:
            recognizer.info = {**recognizer.info, points_key(args.rule): report["operating_points"]}
            recognizer.save(args.write)
    print(report["table"])
    for name in ("today", "chosen"):
        for part, figures in report[name].items():
            if part != "margins":
                print(
                    f"{name:6s} margins on {part:9s} sessions: recall {figures['recall']:.3f}"
                    f", {figures['fa_per_min']:.2f} false activations per Null minute "
                    f"({figures['fa_per_hour']:.1f} per hour), "
                    f"{figures['unwanted_per_min']:.2f} unwanted decisions per Null minute "
                    f"({figures['null_minutes']:.1f} Null min, {figures['instances']} "
                    "gestures)"
                )
    print(
        f"written to {args.out}/ (operating_points.json, tradeoff.png)"
        + (f"; checkpoint with operating points: {args.write}" if args.write else "")
    )
    return 0
