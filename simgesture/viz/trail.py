"""The vehicle's trail: poses cut into line pieces of a fixed number of steps."""

from __future__ import annotations

import numpy as np

TRAIL_PIECE_SAMPLES = 10
"""Vehicle poses per piece of the trail line (one ``world/trajectory`` row per piece)."""


class Trail:
    """The vehicle positions that arrived and are not yet in a piece."""

    def __init__(self) -> None:
        self._times: list[np.ndarray] = []
        self._points: list[np.ndarray] = []

    def add(self, times: np.ndarray, positions: np.ndarray) -> None:
        self._times.append(times)
        self._points.append(positions)

    def cut(self, *, final: bool = False) -> tuple[np.ndarray, list[np.ndarray]] | None:
        """The pieces of ``TRAIL_PIECE_SAMPLES`` steps the poses make, each starting where the
        previous one ended, with the time each ends at; ``None`` when there is none yet.

        Pieces are counted from the first pose, not from the last cut, so how callers batch
        their calls does not change the trail; the poses of an unfinished piece wait for the
        next cut (``final``: the last piece, at close, may be shorter)."""
        if not self._times:
            return None
        times, points = np.concatenate(self._times), np.concatenate(self._points)
        steps = len(times) - 1
        cut = steps if final else steps - steps % TRAIL_PIECE_SAMPLES
        # the pose at the cut starts the next piece
        self._times[:] = [times[cut:]]
        self._points[:] = [points[cut:]]
        if cut < 1:
            return None
        starts = np.arange(0, cut, TRAIL_PIECE_SAMPLES)
        ends = np.minimum(starts + TRAIL_PIECE_SAMPLES, cut)
        strips = [points[a : b + 1] for a, b in zip(starts, ends, strict=True)]
        # a piece appears when the vehicle reaches its end: the trail follows the vehicle
        return times[ends], strips
