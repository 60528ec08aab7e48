"""Where an output came from: the command that made it and the code it ran.

Checkpoints and datasets record this, so that a figure can be traced to the command, the data
and the commit that produced it. The command is what ``simgesture`` was given on the command
line (``simgesture.cli.main`` records it); code called as a library records none.
"""

from __future__ import annotations

import shlex
import subprocess
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

_command: str | None = None


def record_command(argv: Sequence[str]) -> None:
    """Remember the command line of this process (``simgesture`` and its arguments)."""
    global _command
    _command = shlex.join(["simgesture", *argv])


def command() -> str | None:
    """The ``simgesture`` command line this process runs, or None when it runs as a library."""
    return _command


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip()


@lru_cache(maxsize=1)
def code_version() -> dict[str, Any]:
    """The package's version, and the git commit of the checkout it runs from (None when it
    is installed from a wheel), with whether tracked files differed from that commit."""
    from simgesture import __version__

    commit = _git("rev-parse", "HEAD")
    dirty = None
    if commit:
        status = _git("status", "--porcelain", "--untracked-files=no")
        dirty = None if status is None else bool(status)
    return {"simgesture": __version__, "commit": commit or None, "dirty": dirty}


def describe_code(code: dict[str, Any]) -> str:
    """``0.1.0 at 1a2b3c4`` (``+ local changes`` when the checkout differed)."""
    commit = code.get("commit")
    text = f"{code.get('simgesture', '?')}"
    if commit:
        text += f" at {commit[:10]}" + (" + local changes" if code.get("dirty") else "")
    else:
        text += " (no commit recorded)"
    return text
