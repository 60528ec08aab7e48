"""Files written whole or not at all: ``atomic_path`` gives a temporary name beside the target,
renamed into place only once the file is written whole, so a failed write (a full disk, an
interruption) leaves the previous good file. ``write_text`` and ``write_bytes`` use it."""

from __future__ import annotations

import csv
import errno
import io
import os
import shutil
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

LOW_SPACE_BYTES = 64 * 1024 * 1024  # below this, a failed write is put down to a full disk


class OutputError(ValueError):
    """An output that cannot be written where it was asked to go; the message says why and
    what to do."""


def _disk_full(error: BaseException, folder: Path) -> bool:
    if isinstance(error, OSError) and error.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    try:  # libraries that write for us (torch, rerun) report a full disk in their own words
        return shutil.disk_usage(folder).free < LOW_SPACE_BYTES
    except OSError:
        return False


def partial_path(path: Path) -> Path:
    """Where ``path`` is written before it is whole: a hidden name beside it, the suffix kept
    (writers such as matplotlib and rerun choose the format by it)."""
    return path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` to write; on success it replaces ``path``,
    on any error it is removed and ``path`` keeps what it held. A write that fails on a full
    disk is an ``OutputError`` that says so."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = partial_path(path)
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException as error:
        temporary.unlink(missing_ok=True)
        full = disk_full(error, path)
        if full is not None:
            raise full from None
        raise


def disk_full(error: BaseException, path: Path) -> OutputError | None:
    """The error to report when writing ``path`` failed with ``error`` on a full disk (in the
    words of whichever library wrote it), else None."""
    if not (isinstance(error, Exception) and _disk_full(error, path.parent)):
        return None
    free = shutil.disk_usage(path.parent).free / 1e6
    kept = f"the previous {path.name} is kept" if path.exists() else "nothing written"
    return OutputError(
        f"{path}: the disk is full ({free:.0f} MB free); {kept}. Free some space, or write "
        "elsewhere"
    )


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """``text`` into ``path``, atomically (UTF-8, newlines as given)."""
    with atomic_path(path) as temporary, open(temporary, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """``data`` into ``path``, atomically."""
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)
    return Path(path)


def check_writable(path: str | os.PathLike[str], what: str = "output") -> Path:
    """Fail now, before long work, when ``path`` (a file to write) cannot be written: its
    folder cannot be made, or is not writable, or ``path`` is a folder."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {path}: is a folder, expected a file to write")
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{what} {path}: cannot make its folder ({error.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise OutputError(f"{what} {path}: its folder {folder} is not writable")
    return path


def write_csv(path: str | os.PathLike[str], rows: Iterable[Iterable[Any]]) -> Path:
    """``rows`` as CSV lines into ``path``, atomically."""
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows(rows)
    return write_text(path, text.getvalue())


def save_figure(figure: Any, path: str | os.PathLike[str], **options: Any) -> Path:
    """A matplotlib ``figure`` saved to ``path`` (its format by the suffix), atomically."""
    with atomic_path(path) as temporary:
        figure.savefig(temporary, **options)
    return Path(path)
