"""The one dataset reader of the commands: progress as it reads, repairs and skipped sessions
reported, and the checks a command makes of a dataset against a checkpoint."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from simgesture.cli.progress import StatusLine, counted
from simgesture.recognition.data.selection import check_streams, session_keys

if TYPE_CHECKING:
    from simgesture.recognition.model.checkpoint import Recognizer
    from simgesture.streams.types import Dataset


def read_dataset(
    path: str,
    max_gap_s: float | None = None,
    rate_tolerance: float | None = None,
    skip_bad_sessions: bool = False,
    *,
    sessions: Sequence[str] | None = None,
    recognizer: Recognizer | None = None,
) -> Dataset:
    """Read a dataset (or only ``sessions``: keys such as ``P01/S1``, or participant ids for
    all of theirs) with progress on
    stderr; report repairs and skipped sessions there. With ``recognizer``, the manifest is
    checked to provide its streams before any session is read."""
    from simgesture.streams.recorded import discover_sessions, read_manifest
    from simgesture.streams.recorded import read_dataset as read_recorded

    manifest = None
    if recognizer is not None or sessions is not None:
        manifest = read_manifest(path)
        if recognizer is not None:
            check_streams(recognizer.stream_ids, manifest)
        found = [f"{p}/{s}" for p, s in discover_sessions(path, manifest)]
        if not found:
            raise ValueError(f"{path}: no sessions found")
        sessions = session_keys(found, sessions)
    status = StatusLine()
    try:
        dataset = read_recorded(
            path,
            max_gap_s,
            lambda done, total, key: status.show(
                counted(f"reading {path}", done, total, key) + " sessions", final=done == total
            ),
            rate_tolerance=rate_tolerance,
            skip_bad_sessions=skip_bad_sessions,
            sessions=sessions,
            manifest=manifest,
        )
    finally:
        status.close()
    for session in dataset.sessions:
        for repair in session.repairs:
            print(f"repaired: {repair}", file=sys.stderr)
    for reason in dataset.skipped:
        print(f"skipped: {reason}", file=sys.stderr)
    if dataset.skipped:
        total = len(dataset.skipped) + len(dataset.sessions)
        print(
            f"skipped {len(dataset.skipped)} of {total} sessions (--skip-bad-sessions)",
            file=sys.stderr,
        )
    return dataset


def timing_limit(key: str) -> Callable[[str], float]:
    """An argparse type: a number the reader accepts as its timing limit ``key``."""

    def parse(text: str) -> float:
        from simgesture.streams.synchronise import limit_problem

        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        problem = limit_problem("the value", key, value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value

    return parse
