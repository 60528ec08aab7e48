"""The class colours of a recording: one fixed colour per class of the vocabulary."""

from __future__ import annotations

from collections.abc import Sequence

CLASS_PALETTE: tuple[tuple[int, int, int, int], ...] = tuple(
    (int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16), 255)
    for h in [
        "1f77b4",
        "aec7e8",
        "ff7f0e",
        "ffbb78",
        "2ca02c",
        "98df8a",
        "d62728",
        "ff9896",
        "9467bd",
        "c5b0d5",
        "8c564b",
        "c49c94",
        "e377c2",
        "f7b6d2",
        "7f7f7f",
        "c7c7c7",
        "bcbd22",
        "dbdb8d",
        "17becf",
        "9edae5",
    ]
)
"""Matplotlib's qualitative tab20: class j of the vocabulary is drawn in colour j (mod 20), so a
class has the same colour in every run and every view."""

NULL_COLOR = (250, 250, 250, 255)
"""The Null class: near-white (drawn wider), apart from every tab20 colour."""


def class_color(index: int) -> tuple[int, int, int, int]:
    """The colour of class ``index`` of the vocabulary."""
    return CLASS_PALETTE[index % len(CLASS_PALETTE)]


def hex_color(color: Sequence[int]) -> str:
    """``color``'s red, green and blue as ``"#rrggbb"``."""
    return "#" + "".join(f"{c:02x}" for c in color[:3])
