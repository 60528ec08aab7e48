"""Where an output came from: the command that made it and the code it ran.

Checkpoints and datasets record this, so that a figure can be traced to the command, the data
and the commit that produced it. The command is what ``simgesture`` was given on the command
line (``simgesture.cli.main`` records it); code called as a library records none.
"""

from __future__ import annotations

import hashlib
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


# What a run's behaviour depends on: the package, its bundled assets and scenarios.
CODE_PATHS = ("simgesture", "assets", "scenarios", "pyproject.toml")


def _checkout_changes() -> str | None:
    """sha256 of the uncommitted changes to ``CODE_PATHS`` (tracked files' diff against HEAD,
    and untracked files' bytes); None when there are none."""
    top = [f":(top){path}" for path in CODE_PATHS]  # from the checkout's root, not this folder
    diff = _git("diff", "HEAD", "--binary", "--", *top)
    untracked = _git("ls-files", "--others", "--exclude-standard", "--full-name", "--", *top)
    if diff is None or untracked is None:
        return None
    if not diff and not untracked:
        return None
    root = _git("rev-parse", "--show-toplevel")
    hasher = hashlib.sha256(diff.encode())
    for name in sorted(untracked.splitlines()):
        hasher.update(name.encode())
        path = Path(root or ".") / name
        if path.is_file():
            hasher.update(path.read_bytes())
    return hasher.hexdigest()


def _package_digest() -> str:
    """sha256 of the installed package's files (a wheel has no commit to name)."""
    package = Path(__file__).parent
    hasher = hashlib.sha256()
    for path in sorted(package.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            hasher.update(str(path.relative_to(package)).encode())
            hasher.update(path.read_bytes())
    return hasher.hexdigest()


@lru_cache(maxsize=1)
def code_version() -> dict[str, Any]:
    """The package's version and the code it runs: in a git checkout, the commit and a digest
    of any uncommitted change (None when there is none); installed from a wheel, no commit
    and a digest of the package's files. ``code_id`` spells it in one word."""
    from simgesture import __version__

    commit = _git("rev-parse", "HEAD")
    digest = _checkout_changes() if commit else _package_digest()
    return {
        "simgesture": __version__,
        "commit": commit or None,
        "dirty": bool(digest) if commit else None,
        "digest": digest,
    }


def code_id(code: dict[str, Any]) -> str:
    """One word for a code version: the commit (``+`` the first 12 hex digits of the digest
    of its uncommitted changes), or ``wheel-VERSION+DIGEST`` for an installed package."""
    commit, digest = code.get("commit"), code.get("digest")
    if commit:
        return commit + (f"+{digest[:12]}" if digest else "")
    return f"wheel-{code.get('simgesture', '?')}" + (f"+{digest[:12]}" if digest else "")


def describe_code(code: dict[str, Any]) -> str:
    """``0.1.0 at 1a2b3c4`` (``+ local changes`` when the checkout differed)."""
    commit = code.get("commit")
    text = f"{code.get('simgesture', '?')}"
    if commit:
        text += f" at {commit[:10]}" + (" + local changes" if code.get("dirty") else "")
    else:
        text += " (no commit recorded)"
    return text
