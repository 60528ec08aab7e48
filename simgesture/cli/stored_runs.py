"""``simgesture rescore RUN_OR_STUDY`` and ``simgesture record RUN``: a stored run (or a
whole study) scored again, or recorded, from its run logs without flying it again.

Exit status: 0 done; 2 for a folder without a run log (made before the log existed), a log of
a schema this code cannot read, a run that was cut short, or a study that cannot be read.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from simgesture.cli.common import HelpWithDefaults
from simgesture.missions.options import RunOptions
from simgesture.recognition.decisions.crediting import CREDIT_S


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture rescore`` and ``simgesture record``."""
    rescore = commands.add_parser(
        "rescore",
        help="score a stored run or study again from its run logs, without flying",
        formatter_class=HelpWithDefaults,
    )
    rescore.add_argument(
        "folder", type=Path, help="a run folder (its events.jsonl) or a study folder"
    )
    rescore.add_argument(
        "--credit-s",
        type=float,
        default=CREDIT_S,
        help="s after a gesture's end in which a decision or an accepted command is still about it",
    )
    rescore.set_defaults(handler=_rescore)
    record = commands.add_parser(
        "record",
        help="write a stored run's Rerun recording from its run log, without flying",
        formatter_class=HelpWithDefaults,
    )
    record.add_argument("folder", type=Path, help="a run folder (its events.jsonl)")
    record.add_argument(
        "--out", type=Path, default=None, help="the .rrd to write (default: FOLDER/recording.rrd)"
    )
    record.add_argument(
        "--camera-fps",
        type=float,
        default=RunOptions.camera_fps,
        help="onboard camera frames per second, rendered again at the logged poses (0: none)",
    )
    record.set_defaults(handler=_record)


def _is_study(folder: Path) -> bool:
    return (folder / "results.csv").is_file() or (folder / "study.json").is_file()


def _rescore(args: argparse.Namespace) -> int:
    from simgesture.missions.scoring import ScoreSettings

    settings = ScoreSettings(credit_s=args.credit_s)
    folder: Path = args.folder
    if _is_study(folder):
        from simgesture.outputs import folder_lock
        from simgesture.study.runner import RUNS, rescore_table

        if not (folder / RUNS).is_dir():
            raise ValueError(
                f"{folder}: a study without stored run logs ({RUNS}/): it was flown before the "
                "run log existed and cannot be re-scored; fly it again"
            )
        with folder_lock(folder, "`simgesture rescore`"):
            table = rescore_table(folder, settings)
        print(f"{len(table.rows)} runs re-scored: {folder}/results.csv, {folder}/report.md")
        return 0
    from simgesture.missions.stored import rescore_run

    score = rescore_run(folder, settings)
    verdict = "success" if score.success else f"failed: {score.failure_reason}"
    print(f"{folder}/score.json re-scored ({verdict})", file=sys.stderr)
    return 0


def _record(args: argparse.Namespace) -> int:
    from simgesture.missions.export import export_recording

    if not args.camera_fps >= 0:
        raise ValueError(f"--camera-fps must be at least 0, got {args.camera_fps}")
    out = export_recording(args.folder, args.out, args.camera_fps)
    print(f"written {out}", file=sys.stderr)
    return 0
