"""What the report's figures share: headless matplotlib, saving as PNG and SVG, grouped
bars' offsets and the legend above the axes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from simgesture.atomic import save_figure


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend, imported only when a figure is drawn."""
    import matplotlib

    matplotlib.use("Agg")  # headless: the study runs on machines with no display
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: Path) -> None:
    """The figure as ``path`` (PNG) and as the same name with ``.svg`` beside it, each
    written atomically."""
    save_figure(fig, path, dpi=110, bbox_inches="tight")
    save_figure(fig, path.with_suffix(".svg"), bbox_inches="tight", metadata={"Date": None})


def offsets(count: int, width: float) -> np.ndarray:
    """Where each of ``count`` grouped bars sits about its group's centre."""
    return (np.arange(count) - (count - 1) / 2) * width


def legend_above(ax: Any, conditions: int) -> None:
    """The conditions' legend in one row above the axes (up to six a row), off the data."""
    ax.legend(
        fontsize=7,
        ncol=min(6, conditions),
        loc="lower center",
        bbox_to_anchor=(0.5, 1.01),
        frameon=False,
        title="condition",
        title_fontsize=7,
    )
