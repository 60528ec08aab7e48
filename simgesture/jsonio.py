"""Valid JSON out of values that may hold NaN or infinities: ``null`` in their place.

Python's ``json`` writes ``NaN`` and ``Infinity``, which no strict JSON reader accepts; every
JSON file and line the project writes goes through ``dumps`` or ``write_json``.
"""

from __future__ import annotations

import json
import math
import numbers
from pathlib import Path
from typing import Any

from simgesture.atomic import write_text


def finite(value: Any) -> Any:
    """``value`` with every non-finite number, however deeply nested, as None (and numpy
    scalars as plain numbers); tuples become lists, as JSON has them."""
    if isinstance(value, bool | numbers.Integral):
        return value if isinstance(value, bool | int) else int(value)
    if isinstance(value, numbers.Real):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v) for v in value]
    return value


def dumps(value: Any) -> str:
    """Indented, strict JSON: a NaN that escaped ``finite`` raises rather than being written."""
    return json.dumps(finite(value), indent=2, allow_nan=False)


def write_json(path: Path, value: Any) -> None:
    """``dumps(value)`` and a newline into ``path`` (atomically: a failed write keeps the file
    as it was), its folder made if need be."""
    write_text(path, dumps(value) + "\n")
