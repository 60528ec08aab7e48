"""Labelled heatmaps as PNG (and SVG beside it), drawn with matplotlib (Agg, headless).

``heatmap_png(matrix, row_labels, column_labels, title, path, diverging)`` draws one matrix:
a title, row labels on the left, column labels above the grid at 45°, the value in each cell
(where asked), optional notes right of each row and a colour bar labelled with the quantity.
Diverging maps (``DIVERGING``: blue negative, white zero, red positive) put white at 0 and are
symmetric about it unless ``limits`` say otherwise; sequential maps (``SEQUENTIAL``) run from
pale yellow (low) to dark blue (high). NaN cells are grey (``MISSING``), with no value.
The figure grows with the matrix: every cell has the same size in inches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from simgesture.atomic import save_figure

# matplotlib colour maps (ColorBrewer RdBu reversed, and YlGnBu).
DIVERGING = "RdBu_r"
SEQUENTIAL = "YlGnBu"
MISSING = (215, 215, 215)  # RGB of NaN cells
DPI = 120
CELL_H = 0.32  # inches
MIN_CELL_W = 0.42
BAR_W, MIN_BAR_H = 0.16, 1.6  # the colour bar's width and least height, inches
GAP = 0.12  # between the grid, the notes and the colour bar, inches


def value_range(matrix: np.ndarray, diverging: bool) -> tuple[float, float]:
    """Colour-scale limits: ±max|v| for diverging maps, [min(0, lo), hi] for sequential."""
    finite = matrix[np.isfinite(matrix)]
    if finite.size == 0:
        return (-1.0, 1.0) if diverging else (0.0, 1.0)
    if diverging:
        top = float(np.abs(finite).max()) or 1.0
        return -top, top
    lo, hi = min(0.0, float(finite.min())), float(finite.max())
    return (lo, hi) if hi > lo else (lo, lo + 1.0)


def format_value(value: float, decimals: int) -> str:
    if not math.isfinite(value):
        return ""
    text = f"{value:.{decimals}f}"
    return "0" if text.lstrip("-").strip("0.") == "" else text  # no "-0.00"


def heatmap_png(
    matrix: np.ndarray | Sequence[Sequence[float]],
    row_labels: Sequence[str],
    column_labels: Sequence[str],
    title: str,
    path: str | Path,
    diverging: bool = False,
    *,
    limits: tuple[float, float] | None = None,
    value_label: str = "",
    row_notes: Sequence[str] | None = None,
    notes_header: str = "",
    decimals: int = 2,
    show_values: bool = True,
    label_angle: float = 45.0,
    row_title: str = "",
    column_title: str = "",
    svg: bool = True,
) -> Path:
    """Draw ``matrix`` (rows × columns) as a labelled heatmap PNG at ``path``; returns it.

    ``title`` may hold several lines ("\\n"). ``limits`` fixes the colour scale (otherwise
    see ``value_range``); values outside are clipped in colour, not in the printed numbers.
    ``row_notes`` are short texts drawn right of each row (e.g. window counts) under
    ``notes_header``; ``value_label`` names the colour bar's quantity (with its unit);
    ``row_title`` and ``column_title`` name the axes. With ``svg`` the same figure is also
    saved beside the PNG, with the suffix ``.svg``."""
    values = np.asarray(matrix, dtype=float)
    if values.ndim != 2 or values.shape != (len(row_labels), len(column_labels)):
        raise ValueError(
            f"heatmap: matrix {values.shape} does not match "
            f"{len(row_labels)} row and {len(column_labels)} column labels"
        )
    if row_notes is not None and len(row_notes) != len(row_labels):
        raise ValueError("heatmap: one row note per row")
    lo, hi = limits if limits is not None else value_range(values, diverging)
    if not hi > lo:
        raise ValueError(f"heatmap: empty colour range {lo}..{hi}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize, TwoSlopeNorm

    rows, cols = values.shape
    texts = [[format_value(v, decimals) for v in row] for row in values]
    widest = max((len(t) for row in texts for t in row), default=0) if show_values else 0
    cell_w = max(MIN_CELL_W, 0.07 * widest + 0.14)
    grid_w, grid_h = cols * cell_w, rows * CELL_H
    # Diverging maps put white at zero whenever zero is in range.
    norm = TwoSlopeNorm(0.0, lo, hi) if diverging and lo < 0.0 < hi else Normalize(lo, hi)
    cmap = matplotlib.colormaps[DIVERGING if diverging else SEQUENTIAL].with_extremes(
        bad=tuple(c / 255 for c in MISSING)
    )

    # The grid fills the figure; labels, notes and the colour bar lie outside it and
    # ``bbox_inches="tight"`` grows the saved image to hold them.
    figure = plt.figure(figsize=(grid_w, grid_h), dpi=DPI)
    axes = figure.add_axes((0.0, 0.0, 1.0, 1.0))
    image = axes.imshow(
        np.ma.masked_invalid(values), cmap=cmap, norm=norm, aspect="auto", interpolation="nearest"
    )
    axes.set_xticks(
        np.arange(cols),
        column_labels,
        rotation=label_angle,
        ha="left",
        rotation_mode="anchor",
        fontsize=9,
    )
    axes.set_yticks(np.arange(rows), row_labels, fontsize=9)
    axes.xaxis.tick_top()
    axes.xaxis.set_label_position("top")
    axes.tick_params(length=0)
    axes.set_xticks(np.arange(cols + 1) - 0.5, minor=True)
    axes.set_yticks(np.arange(rows + 1) - 0.5, minor=True)
    axes.grid(which="minor", color="white", linewidth=1.0)
    axes.tick_params(which="minor", length=0)
    for side in axes.spines.values():
        side.set_visible(False)
    if column_title:
        axes.set_xlabel(column_title, fontsize=9)
    if row_title:
        axes.set_ylabel(row_title, fontsize=9)
    axes.set_title(title, fontsize=10, loc="left", pad=8)

    for i in range(rows):
        for j in range(cols):
            v = values[i, j]
            if not math.isfinite(v):
                axes.text(j, i, "–", ha="center", va="center", fontsize=8, color="0.45")
            elif show_values:
                r, g, b, _ = cmap(norm(v))
                ink = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.55 else "white"
                axes.text(j, i, texts[i][j], ha="center", va="center", fontsize=8, color=ink)

    notes_w = 0.0
    if row_notes is not None:
        # Notes sit right of the grid, in inches from its edge (axes x: grid widths).
        x = 1.0 + GAP / grid_w
        placed = [
            axes.text(
                x,
                1.0 - (i + 0.5) / rows,
                note,
                transform=axes.transAxes,
                ha="left",
                va="center",
                fontsize=8,
            )
            for i, note in enumerate(row_notes)
        ]
        if notes_header:
            placed.append(
                axes.text(
                    x,
                    1.0 + 0.04 / grid_h,
                    notes_header,
                    transform=axes.transAxes,
                    ha="left",
                    va="bottom",
                    fontsize=8,
                    style="italic",
                )
            )
        renderer = figure.canvas.get_renderer()
        notes_w = max(t.get_window_extent(renderer).width for t in placed) / DPI + GAP

    bar_h = max(grid_h, MIN_BAR_H)
    bar = figure.add_axes(
        (1.0 + (GAP + notes_w) / grid_w, 1.0 - bar_h / grid_h, BAR_W / grid_w, bar_h / grid_h)
    )
    colour_bar = figure.colorbar(image, cax=bar)
    ticks = np.linspace(lo, hi, 5)
    if diverging and lo < 0.0 < hi and not np.isclose(ticks, 0.0).any():
        ticks = np.sort(np.append(ticks, 0.0))
    colour_bar.set_ticks(ticks, labels=[format_value(t, max(decimals, 2)) for t in ticks])
    colour_bar.ax.tick_params(labelsize=8)
    if value_label:
        colour_bar.set_label(value_label, fontsize=9)

    path = Path(path)
    save_figure(figure, path, dpi=DPI, bbox_inches="tight", pad_inches=0.15, facecolor="white")
    if svg:
        with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text
            save_figure(
                figure,
                path.with_suffix(".svg"),
                bbox_inches="tight",
                pad_inches=0.15,
                facecolor="white",
            )
    plt.close(figure)
    return path
