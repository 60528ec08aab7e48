"""Output folders that are owned, so that nothing is mixed.

``claim`` records in each output folder which command wrote it and with which settings
(``simgesture-output.json``). A command refuses a folder that holds another command's output,
or its own under other settings, unless told to replace it (``force``); a folder of the same
command and settings is written again, or, for a command that resumes (a study, an ablation),
added to. A replaced output is set aside, dropped once the new one is complete, and put back
whole if the new one is cut short, so a folder never mixes two outputs. The record says whether
the output is being written, complete, or partial (cut short). Files themselves are written
atomically (``simgesture.atomic``). ``folder_lock`` keeps a second writer out of a folder.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from simgesture.atomic import OutputError, write_text
from simgesture.jsonio import dumps, finite

OWNER_FILE = "simgesture-output.json"


@dataclass(frozen=True)
class Claim:
    """An output folder this process writes; ``finish`` marks it complete, ``interrupted``
    partial."""

    folder: Path
    command: str
    settings: dict[str, Any]
    resumed: bool = False  # the folder's earlier output is kept and added to
    replaced: Path | None = None  # where the earlier output waits until this one is whole

    def _record(self, state: str) -> None:
        record = {"command": self.command, "settings": self.settings, "state": state}
        write_text(self.folder / OWNER_FILE, dumps(record) + "\n")

    def finish(self) -> None:
        self._record("complete")

    def interrupted(self) -> None:
        self._record("partial")

    def __enter__(self) -> Claim:
        return self

    def __exit__(self, kind: type[BaseException] | None, *_: object) -> None:
        """Complete when the block ended normally. Cut short (an error, an interruption):
        an output it was replacing comes back whole, the new one removed; else what it wrote
        is marked partial, or, when it wrote nothing, the folder is left as it was found."""
        if kind is None:
            self.finish()
            if self.replaced is not None:
                shutil.rmtree(self.replaced)
            return
        kept = (LOCK_FILE, self.replaced.name if self.replaced is not None else "")
        written = [p for p in self.folder.iterdir() if p.name not in (*kept, OWNER_FILE)]
        if self.replaced is not None:
            for entry in [*written, self.folder / OWNER_FILE]:
                _remove(entry)
            for entry in self.replaced.iterdir():
                entry.rename(self.folder / entry.name)
            self.replaced.rmdir()
        elif written or self.resumed:
            self.interrupted()
        else:
            (self.folder / OWNER_FILE).unlink(missing_ok=True)
            with contextlib.suppress(OSError):  # not empty (a study's lock file): it stays
                self.folder.rmdir()


def _remove(entry: Path) -> None:
    if entry.is_dir() and not entry.is_symlink():
        shutil.rmtree(entry)
    else:
        entry.unlink(missing_ok=True)


def read_owner(folder: Path) -> dict[str, Any] | None:
    """The ownership record of ``folder``, or None when it has none; an unreadable one is
    an ``OutputError`` naming the file."""
    path = folder / OWNER_FILE
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise OutputError(f"{path}: not a readable ownership record ({error})") from None
    if not isinstance(record, dict) or not isinstance(record.get("command"), str):
        raise OutputError(f"{path}: not an ownership record")
    return record


def _differences(before: dict[str, Any], now: dict[str, Any]) -> list[str]:
    keys = sorted(set(before) | set(now))
    return [
        f"{key} {before.get(key)!r} -> {now.get(key)!r}"
        for key in keys
        if before.get(key) != now.get(key)
    ]


def _set_aside(folder: Path) -> Path:
    """Move everything in ``folder`` (its lock file aside) into a hidden folder inside it,
    to be dropped once the new output is written, or put back if nothing new was."""
    protected = {Path.cwd().resolve(), Path.home().resolve(), Path("/")}
    resolved = folder.resolve()
    if resolved in protected or any(p == resolved for p in Path.cwd().resolve().parents):
        raise OutputError(f"{folder}: will not clear this folder (it holds the working folder)")
    if (folder / ".git").exists():
        raise OutputError(f"{folder}: will not clear a git checkout")
    aside = Path(tempfile.mkdtemp(prefix=".replaced-", dir=folder))
    for entry in folder.iterdir():
        if entry.name not in (LOCK_FILE, aside.name):  # a held lock's file stays
            entry.rename(aside / entry.name)
    return aside


def claim(
    folder: str | os.PathLike[str],
    command: str,
    settings: dict[str, Any],
    force: bool = False,
    resumes: bool = False,
) -> Claim:
    """Take ``folder`` for ``command`` run with ``settings`` (JSON values): see the module
    docstring. ``resumes``: a folder of the same command and settings is kept as it is."""
    folder = Path(folder)
    settings = finite(settings)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: is a file, expected an output folder")
    entries = [p for p in folder.iterdir() if p.name != LOCK_FILE] if folder.is_dir() else []
    owner = read_owner(folder) if entries else None
    if entries and not force:
        if owner is None:
            raise OutputError(
                f"{folder}: holds files simgesture did not record writing; use another --out, "
                "or --force to clear it and write there"
            )
        if owner["command"] != command:
            raise OutputError(
                f"{folder}: holds the output of `simgesture {owner['command']}`; use another "
                f"--out, or --force to replace it"
            )
        changed = _differences(owner.get("settings", {}), settings)
        if changed:
            raise OutputError(
                f"{folder}: holds `simgesture {command}` output of other settings "
                f"({'; '.join(changed)}); use another --out, or --force to replace it"
            )
    replacing = bool(entries) and (force or not resumes)
    mine = Claim(
        folder,
        command,
        settings,
        resumed=bool(entries) and not replacing,
        replaced=_set_aside(folder) if replacing else None,
    )
    folder.mkdir(parents=True, exist_ok=True)
    mine._record("writing")
    return mine


LOCK_FILE = ".simgesture.lock"
_held: set[Path] = set()  # folders this process holds the lock of (a lock is re-entrant)


@contextmanager
def folder_lock(folder: str | os.PathLike[str], what: str = "simgesture") -> Iterator[None]:
    """Hold ``folder``'s lock while writing it: a second writer (another process) is refused
    with an ``OutputError`` naming the holder. The operating system releases the lock when its
    holder ends, however it ends."""
    folder = Path(folder).resolve()
    if folder in _held:
        yield
        return
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_FILE
    handle = open(path, "a+")  # noqa: SIM115 -- held open for as long as the lock is
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise OutputError(
                f"{folder}: being written by {holder}; wait for it to end, or use another --out"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(
            f"{what} (pid {os.getpid()} on {socket.gethostname()}, since "
            f"{time.strftime('%Y-%m-%d %H:%M:%S')})"
        )
        handle.flush()
        _held.add(folder)
        try:
            yield
        finally:
            _held.discard(folder)
            fcntl.flock(handle, fcntl.LOCK_UN)
    finally:
        handle.close()
