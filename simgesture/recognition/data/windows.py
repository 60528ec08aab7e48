"""Sliding windows over synchronised sessions, labelled by threshold voting.

A window takes the class whose segments cover at least ``threshold`` of it; otherwise it is a
Null window, or a sync window where it overlaps a synchronisation segment. Each stream gives a
fixed number of samples per window (length × its nominal rate), so no encoder reads padding.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields

import numpy as np

from simgesture.streams.types import Manifest, Segment, Session

GESTURE, NULL, SYNC = 0, 1, 2  # window kinds
MAX_WINDOW_S = 60.0  # s: a gesture window is seconds long; a minute is far past any


@dataclass(frozen=True)
class WindowSettings:
    length_s: float = 3.0  # s of every stream in one window
    step_s: float = 1.0  # s between the starts of two windows (offline)
    threshold: float = 0.75  # fraction of the window a class must cover

    def __post_init__(self) -> None:
        if not (
            0 < self.length_s <= MAX_WINDOW_S
            and 0 < self.step_s <= MAX_WINDOW_S
            and 0.5 < self.threshold <= 1.0
        ):
            raise ValueError(
                f"window length and step must be positive and at most {MAX_WINDOW_S:g} s, and "
                f"the threshold in (0.5, 1], got {self}"
            )

    def samples(self, rate_hz: float) -> int:
        return round(self.length_s * rate_hz)


@dataclass(frozen=True)
class Windows:
    """N windows: per-stream inputs and, per window, label, kind and where it came from."""

    inputs: dict[str, np.ndarray]  # stream id -> (N, T, C) float32
    labels: np.ndarray  # (N,) class id; len(classes) for Null and sync windows
    kinds: np.ndarray  # (N,) GESTURE, NULL or SYNC
    participants: np.ndarray  # (N,) str
    sessions: np.ndarray  # (N,) str
    starts: np.ndarray  # (N,) s, reference timeline
    length_s: float
    touches: np.ndarray | None = None  # (N, classes) bool: the class overlaps the window at all

    def __len__(self) -> int:
        return len(self.labels)

    @property
    def keys(self) -> np.ndarray:
        return np.char.add(
            np.char.add(self.participants.astype(str), "/"), self.sessions.astype(str)
        )

    def select(self, mask: np.ndarray) -> Windows:
        return Windows(
            {k: v[mask] for k, v in self.inputs.items()},
            self.labels[mask],
            self.kinds[mask],
            self.participants[mask],
            self.sessions[mask],
            self.starts[mask],
            self.length_s,
            None if self.touches is None else self.touches[mask],
        )

    @staticmethod
    def concatenate(parts: list[Windows]) -> Windows:
        if not parts:
            raise ValueError("no windows to concatenate")
        first = parts[0]
        arrays = {
            f.name: np.concatenate([getattr(p, f.name) for p in parts])
            for f in fields(Windows)
            if f.name not in ("inputs", "length_s", "touches")
        }
        inputs = {k: np.concatenate([p.inputs[k] for p in parts]) for k in first.inputs}
        touches = (
            None
            if any(p.touches is None for p in parts)
            else np.concatenate([p.touches for p in parts])
        )
        return Windows(inputs=inputs, length_s=first.length_s, touches=touches, **arrays)


def vote(
    start: float, end: float, segments: tuple[Segment, ...], manifest: Manifest, threshold: float
) -> tuple[int, int]:
    """(label, kind) of the window [start, end) by threshold voting."""
    length = end - start
    cover: dict[str, float] = {}
    touches_sync = False
    for s in segments:
        overlap = min(end, s.end) - max(start, s.start)
        if overlap <= 0:
            continue
        if s.label == manifest.sync_label:
            touches_sync = True
        elif s.label != manifest.null_label:
            cover[s.label] = cover.get(s.label, 0.0) + overlap
    if cover:
        label, covered = max(cover.items(), key=lambda item: item[1])
        if covered >= threshold * length - 1e-9:
            return manifest.classes.index(label), GESTURE
    return len(manifest.classes), (SYNC if touches_sync else NULL)


def window_bytes(sessions: list[Session], stream_ids: list[str], settings: WindowSettings) -> int:
    """How many bytes the windows of ``sessions`` take (float32), reckoned before any is cut."""
    total = 0
    for session in sessions:
        streams = [session.streams[s] for s in stream_ids if s in session.streams]
        if not streams:
            continue
        span = min(s.start + len(s.values) / s.rate_hz for s in streams) - max(
            s.start for s in streams
        )
        count = max(0, math.floor((span - settings.length_s) / settings.step_s) + 1)
        per_window = sum(settings.samples(s.rate_hz) * s.values.shape[1] for s in streams)
        total += count * per_window * 4
    return total


def check_memory(needed: int, what: str) -> None:
    """Refuse work whose arrays would not fit in the memory this machine has free."""
    try:
        free = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):  # not Linux: nothing to measure against
        return
    if needed > 0.8 * free:
        raise ValueError(
            f"{what} would take {needed / 2**30:.1f} GiB, more than the "
            f"{free / 2**30:.1f} GiB of memory free"
        )


def session_windows(
    session: Session, manifest: Manifest, stream_ids: list[str], settings: WindowSettings
) -> Windows:
    """Every window of ``session`` over ``stream_ids``, starting at multiples of the step."""
    streams = [session.streams[s] for s in stream_ids]
    first = max(s.start for s in streams)
    last = min(s.start + len(s.values) / s.rate_hz for s in streams) - settings.length_s
    starts = (
        np.arange(
            math.ceil(first / settings.step_s - 1e-9), math.floor(last / settings.step_s + 1e-9) + 1
        )
        * settings.step_s
    )
    inputs = {}
    for sid, stream in zip(stream_ids, streams, strict=True):
        n = settings.samples(stream.rate_hz)
        offsets = np.round((starts - stream.start) * stream.rate_hz).astype(int)
        index = offsets[:, None] + np.arange(n)[None, :]
        inputs[sid] = stream.values[index].astype(np.float32)
    votes = [
        vote(t, t + settings.length_s, session.labels, manifest, settings.threshold) for t in starts
    ]
    labels = np.array([v[0] for v in votes], dtype=np.int64)
    kinds = np.array([v[1] for v in votes], dtype=np.int8)
    count = len(starts)
    return Windows(
        inputs,
        labels,
        kinds,
        np.full(count, session.participant),
        np.full(count, session.session),
        starts,
        settings.length_s,
        _touches(starts, settings.length_s, session.labels, manifest),
    )


def _touches(
    starts: np.ndarray, length_s: float, segments: tuple[Segment, ...], manifest: Manifest
) -> np.ndarray:
    """(N, classes) bool: which classes are performed at some time inside each window."""
    touches = np.zeros((len(starts), len(manifest.classes)), dtype=bool)
    for s in segments:
        if s.label in manifest.classes:
            overlap = (starts < s.end) & (starts + length_s > s.start)
            touches[overlap, manifest.classes.index(s.label)] = True
    return touches
