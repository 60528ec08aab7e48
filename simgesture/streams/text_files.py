"""Text of a recorded dataset's files: a file read as UTF-8 text and a cell read as a decimal
number, each rejected with a ``RecordedFormatError`` naming where."""

from __future__ import annotations

import os
from pathlib import Path

from simgesture.streams.errors import fail as _fail

PathLike = str | os.PathLike[str]


def read_text(path: Path, where: str) -> str:
    """The file's text (UTF-8, a byte-order mark dropped); ``where`` names it in errors."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _fail(where, "file not found") from None
    except OSError as error:
        raise _fail(where, f"cannot read the file ({error.strerror or error})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise _fail(f"{where}:{line}", "not UTF-8 text") from None


def parse_number(cell: str) -> float | None:
    """The cell as a float, or None if it is not a decimal number."""
    text = cell.strip()
    # float() also takes '1_000' and non-ASCII digits, which are not CSV decimal numbers.
    if not text or not text.isascii() or "_" in text:
        return None
    try:
        return float(text)
    except ValueError:
        return None
