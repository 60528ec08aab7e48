"""Horizontal bars with error bars, as PNG and SVG (matplotlib, headless): one bar per row,
labelled on the left, its value printed at its end."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from simgesture.atomic import save_figure

DPI = 120
BAR_H = 0.34  # inches per bar


def bar_chart(
    labels: Sequence[str],
    values: Sequence[float],
    errors: Sequence[float],
    title: str,
    path: str | Path,
    *,
    value_label: str,
    limits: tuple[float, float] = (0.0, 1.0),
    highlight: Sequence[bool] | None = None,
) -> list[Path]:
    """Draw ``values`` ± ``errors`` as bars, top to bottom in the given order, at ``path``
    (``.png``) and beside it (``.svg``); ``highlight`` marks bars drawn in a second colour
    (e.g. a baseline among models). Returns both paths."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    if not len(labels) == len(values) == len(errors):
        raise ValueError("bar chart: one value and one error per label")
    marked = list(highlight) if highlight is not None else [False] * len(labels)
    figure, axis = plt.subplots(figsize=(7.0, 1.1 + BAR_H * len(labels)), layout="constrained")
    rows = list(range(len(labels)))[::-1]  # the first label on top
    colours = ["tab:orange" if m else "tab:blue" for m in marked]
    axis.barh(rows, values, xerr=errors, color=colours, capsize=3, height=0.7)
    for row, value in zip(rows, values, strict=True):
        axis.text(value + 0.01 * (limits[1] - limits[0]), row + 0.18, f"{value:.3f}", fontsize=8)
    axis.set_yticks(rows, labels)
    axis.set_xlim(*limits)
    axis.set_xlabel(value_label)
    axis.set_title(title, fontsize="medium")
    axis.grid(axis="x", alpha=0.3)
    png = Path(path)
    paths = [
        save_figure(figure, png, dpi=DPI),
        save_figure(figure, png.with_suffix(".svg")),
    ]
    plt.close(figure)
    return paths
