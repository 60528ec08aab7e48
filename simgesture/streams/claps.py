"""Clap synchronisation: find the clap bursts in a device's signal and fit its clock map.

Convention: a ``sync_label`` segment spans from the first to the last clap of its burst. The
first clap of a device's first burst maps to the start of the first sync segment, its last clap
to that segment's end, and likewise for the last burst and the last sync segment; scale and
offset are the least-squares fit of those four pairs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from simgesture.streams.errors import fail as _fail
from simgesture.streams.types import ClockMap, DeviceRecording, DeviceSpec, Segment

CLAP_BASELINE_S = 1.0  # running-median window that removes gravity and slow motion
CLAP_SHARPNESS_S = 0.1  # this far either side of a clap the signal is below half its height
CLAP_MIN_SEPARATION_S = 0.1  # closer peaks are one clap (ringing)
CLAP_NOISE_FACTOR = 10.0  # a clap stands this many robust standard deviations above the rest
CLAP_RELATIVE_HEIGHT = 0.4  # ... and at least this fraction of the third-highest sharp peak
BURST_MAX_GAP_S = 1.5  # claps of one burst follow each other within this
BURST_MIN_CLAPS = 3
CLAP_FIT_TOLERANCE_S = 0.1  # largest residual of the four clap anchors
CLAP_MAX_SCALE_ERROR = 1e-3  # |scale - 1| beyond this is no real clock


def find_clap_bursts(time: np.ndarray, magnitude: np.ndarray, rate_hz: float) -> list[np.ndarray]:
    """Clap bursts in a magnitude signal: for each burst, its clap times (``time``'s clock).

    The slow component (a running median over ``CLAP_BASELINE_S``) is removed; a clap is a local
    maximum that is sharp (below half its height ``CLAP_SHARPNESS_S`` either side) and high (over
    ``CLAP_NOISE_FACTOR`` robust standard deviations and ``CLAP_RELATIVE_HEIGHT`` of the
    third-highest sharp peak); its time is refined by a parabola through the three samples around
    it. Claps closer than ``BURST_MAX_GAP_S`` form a burst; a burst has ``BURST_MIN_CLAPS`` or more.
    """
    time = np.asarray(time, dtype=np.float64)
    signal = np.asarray(magnitude, dtype=np.float64)
    n = len(signal)
    if n < 5:
        return []
    window = max(3, round(CLAP_BASELINE_S * rate_hz)) | 1
    half, step = window // 2, max(1, window // 8)
    windows = sliding_window_view(np.pad(signal, half, mode="edge"), window)[::step]
    centres = np.arange(0, n, step)
    baseline = np.interp(np.arange(n), centres, np.median(windows, axis=1))
    height = signal - baseline
    height -= np.median(height)
    sigma = 1.4826 * float(np.median(np.abs(height)))

    i = np.flatnonzero((height[1:-1] > height[:-2]) & (height[1:-1] >= height[2:])) + 1
    k = max(1, math.ceil(CLAP_SHARPNESS_S * rate_hz))
    h = height[i]
    before, after = height[np.maximum(i - k, 0)], height[np.minimum(i + k, n - 1)]
    sharp = (h > 0) & (before < 0.5 * h) & (after < 0.5 * h)
    i, h = i[sharp], h[sharp]
    if not i.size:
        return []
    reference = np.sort(h)[::-1][min(2, len(h) - 1)]
    threshold = max(CLAP_NOISE_FACTOR * sigma, CLAP_RELATIVE_HEIGHT * float(reference))
    peaks = i[h >= threshold]

    kept: list[int] = []
    for p in peaks.tolist():
        if kept and time[p] - time[kept[-1]] < CLAP_MIN_SEPARATION_S:
            if height[p] > height[kept[-1]]:
                kept[-1] = p
        else:
            kept.append(p)
    p = np.asarray(kept, dtype=np.intp)
    y0, y1, y2 = height[p - 1], height[p], height[p + 1]
    curvature = y0 - 2.0 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(curvature < 0, 0.5 * (y0 - y2) / curvature, 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    spacing = np.where(delta >= 0, time[p + 1] - time[p], time[p] - time[p - 1])
    times = time[p] + delta * spacing

    groups = np.split(times, np.flatnonzero(np.diff(times) > BURST_MAX_GAP_S) + 1)
    return [g for g in groups if len(g) >= BURST_MIN_CLAPS]


def clap_clock_map(
    recording: DeviceRecording,
    device: DeviceSpec,
    first_sync: Segment,
    last_sync: Segment,
    where: str,
) -> ClockMap:
    columns = [np.asarray(recording.columns[c], np.float64) for c in device.sync_columns]
    magnitude = np.sqrt(np.sum(np.square(columns), axis=0))
    bursts = find_clap_bursts(recording.time, magnitude, device.rate_hz)
    names = ", ".join(device.sync_columns)
    if len(bursts) < 2:
        raise _fail(
            where,
            f"found {len(bursts)} clap burst{'s' if len(bursts) != 1 else ''} in {names}; need "
            f"at least 2 (at the start and at the end), each of {BURST_MIN_CLAPS} or more claps",
        )
    device_times = np.array([bursts[0][0], bursts[0][-1], bursts[-1][0], bursts[-1][-1]])
    reference = np.array([first_sync.start, first_sync.end, last_sync.start, last_sync.end])
    scale, offset, residual = _robust_fit(device_times, reference)
    if not abs(scale - 1.0) <= CLAP_MAX_SCALE_ERROR:
        raise _fail(
            where,
            f"clap fit gives an implausible clock scale {scale:.6f} (|scale - 1| > "
            f"{CLAP_MAX_SCALE_ERROR:g}): the bursts found do not match the sync segments",
        )
    if residual > CLAP_FIT_TOLERANCE_S:
        raise _fail(
            where,
            f"clap bursts do not match the sync segments (residual {residual:.3f} s > "
            f"{CLAP_FIT_TOLERANCE_S:g} s): claps were missed or extra peaks found",
        )
    return ClockMap(scale=scale, offset=offset)


def _fit(device_times: np.ndarray, reference: np.ndarray) -> tuple[float, float, float]:
    """Least-squares scale and offset, and the largest residual."""
    centre = float(device_times.mean())
    design = np.column_stack([device_times - centre, np.ones(len(device_times))])
    (scale, level), *_ = np.linalg.lstsq(design, reference, rcond=None)
    scale, offset = float(scale), float(level - scale * centre)
    return scale, offset, float(np.max(np.abs(scale * device_times + offset - reference)))


def _robust_fit(device_times: np.ndarray, reference: np.ndarray) -> tuple[float, float, float]:
    """Fit the four anchors (burst 1 first/last, burst 2 first/last); when one clap at an end
    of a burst was missed (a weak first clap, say), that anchor is off by a clap interval: drop
    it and fit the three that agree, keeping at least one anchor in each burst."""
    best = _fit(device_times, reference)
    if best[2] <= CLAP_FIT_TOLERANCE_S:
        return best
    for dropped in range(4):
        keep = np.array([i for i in range(4) if i != dropped])
        candidate = _fit(device_times[keep], reference[keep])
        if candidate[2] < best[2]:
            best = candidate
    return best
