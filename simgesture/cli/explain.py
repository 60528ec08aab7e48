"""``simgesture explain CHECKPOINT DATA``: per-class LLR contributions and attention maps of
a checkpoint on a dataset (``simgesture.recognition.evaluation.explanations``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from simgesture.cli.common import add_sessions_argument
from simgesture.cli.reading import read_dataset
from simgesture.outputs import claim


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture explain``."""
    parser = commands.add_parser(
        "explain",
        help="per-class LLR contributions and attention maps of a checkpoint",
        description="Per-class mean LLR contribution of each modality (LLR fusion) or mean "
        "attention maps (attention fusion) on a dataset's gesture windows, as "
        "CSV/JSON and PNG heatmaps.",
    )
    parser.add_argument("checkpoint", help="a recogniser checkpoint (checkpoint.pt)")
    parser.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    parser.add_argument(
        "--out", default=None, help="output folder (default: <checkpoint's folder>/explain)"
    )
    add_sessions_argument(parser, use="explain only")
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into --out even when it holds other output: replaces it",
    )
    parser.set_defaults(handler=_explain)


def _explain(args: argparse.Namespace) -> int:
    from simgesture.recognition.evaluation.explanations import explain
    from simgesture.recognition.model.checkpoint import BASELINE, Recognizer

    out = Path(args.out) if args.out else Path(args.checkpoint).parent / "explain"
    sessions = args.sessions
    recognizer = Recognizer.load(args.checkpoint)
    settings = {"checkpoint": str(Path(args.checkpoint).resolve()), "sessions": sessions}
    with claim(out, "explain", {**settings, "data": str(Path(args.data).resolve())}, args.force):
        dataset = read_dataset(args.data, sessions=sessions, recognizer=recognizer)
        summary = explain(recognizer, dataset, out, sessions)
    print(
        f"{summary['fusion']} fusion, {summary['windows']} gesture windows from "
        f"{len(summary['sessions'])} session(s), accuracy {summary['accuracy']:.3f}"
    )
    if summary["kind"] == BASELINE:
        print(
            "a baseline checkpoint has no per-modality LLRs or attention: only the per-class "
            "accuracy is written"
        )
    print(f"written to {out}/: {', '.join(summary['files'])}")
    return 0
