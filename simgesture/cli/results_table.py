"""``simgesture results-table``: the cross-validated runs of ``simgesture train`` side by side.

One Markdown row per run folder (its ``metrics.json``): split, recogniser, fusion, folds, then
mean ± std over the folds of window macro F1, precision, recall, Null-rejection AUROC and the
per-segment macro F1 of the vote and of accumulated evidence. ``--folds`` restricts every run
to the folds named, so runs over different fold sets can be read on the same ones.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from simgesture.cli.common import names

COLUMNS = (
    ("macro_f1", "macro F1"),
    ("macro_precision", "precision"),
    ("macro_recall", "recall"),
    ("null_rejection_auroc", "Null AUROC"),
    ("segment_vote_macro_f1", "segment F1, vote"),
    ("segment_evidence_macro_f1", "segment F1, evidence"),
)


def read_run(folder: Path) -> dict[str, Any]:
    path = folder / "metrics.json"
    if not path.is_file():
        raise FileNotFoundError(f"{folder}: no metrics.json (not a finished simgesture train run)")
    try:
        return json.loads(path.read_text())
    except ValueError as error:
        raise ValueError(f"{path}: not readable JSON ({error})") from None


def mean_std(values: list[float | None]) -> str:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    if not finite:
        return "–"
    return f"{np.mean(finite):.3f} ± {np.std(finite):.3f}"


def table(runs: dict[str, dict[str, Any]], folds: list[str] | None = None) -> str:
    """The Markdown table of ``runs`` (label → summary), over ``folds`` where given."""
    head = ["run", "split", "recogniser", "fusion", "folds", *(title for _, title in COLUMNS)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, summary in runs.items():
        chosen = [f for f in summary["folds"] if not folds or f["fold"] in folds]
        if folds and len(chosen) != len(folds):
            missing = sorted(set(folds) - {f["fold"] for f in chosen})
            raise ValueError(f"{label}: has no fold {', '.join(missing)}")
        cells = [
            label,
            summary["split"],
            summary["config"],
            summary["fusion"],
            str(len(chosen)),
            *(mean_std([f.get(key) for f in chosen]) for key, _ in COLUMNS),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture results-table``."""
    parser = commands.add_parser(
        "results-table",
        help="cross-validated runs side by side, as a Markdown table",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("runs", nargs="+", help="run folders written by simgesture train")
    parser.add_argument(
        "--folds",
        type=names,
        default=None,
        metavar="P01,P02",
        help="only these folds of every run, comma-separated",
    )
    parser.set_defaults(handler=_results_table)


def _results_table(args: argparse.Namespace) -> int:
    runs = {Path(r).name: read_run(Path(r)) for r in args.runs}
    try:
        text = table(runs, args.folds)
    except KeyError as error:
        raise ValueError(f"a run's metrics.json lacks the field {error}") from None
    print(text)
    return 0
