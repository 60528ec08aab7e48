"""Checks of what callers hand the recorder: each returns the input in the form it is logged
in, or raises ``ValueError`` naming ``what`` was wrong."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import rerun as rr


def as_times(times: Any, what: str) -> np.ndarray:
    """``times`` as a one-dimensional float64 array of finite values."""
    t = np.array(times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"{what}: times must be one-dimensional, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{what}: times must be finite")
    return t


def as_rows(values: Any, n: int, what: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """``values`` as a float64 copy of shape ``(n, *shape)`` (``None``: any size)."""
    v = np.array(values, dtype=np.float64)
    want = (n, *shape)
    if v.ndim != len(want) or any(
        w is not None and s != w for s, w in zip(v.shape, want, strict=True)
    ):
        pretty = "(" + ", ".join("*" if w is None else str(w) for w in want) + ")"
        raise ValueError(f"{what}: expected shape {pretty}, got {v.shape}")
    return v


def as_names(names: Sequence[str], count: int, what: str) -> list[str]:
    """``names`` as ``count`` unique strings."""
    names = [str(n) for n in names]
    if len(names) != count:
        raise ValueError(f"{what}: expected {count} names, got {len(names)}")
    if len(set(names)) != len(names):
        raise ValueError(f"{what}: names must be unique, got {names}")
    return names


def as_texts(texts: Sequence[str], n: int, what: str) -> list[str]:
    """``texts`` as ``n`` strings, one per time."""
    texts = [str(s) for s in texts]
    if len(texts) != n:
        raise ValueError(f"{what}: expected {n} entries (one per time), got {len(texts)}")
    return texts


def path_part(name: str) -> str:
    """``name`` escaped as one part of an entity path."""
    return rr.escape_entity_path_part(str(name))


def as_rgb_image(image: Any, what: str) -> np.ndarray:
    """``image`` as a contiguous uint8 array, RGB (H, W, 3) or grey (H, W)."""
    img = np.asarray(image)
    if img.dtype != np.uint8 or not (img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 3)):
        raise ValueError(
            f"{what}: expected a uint8 image of shape (H, W, 3) or (H, W), got "
            f"{img.dtype} {img.shape}"
        )
    return np.ascontiguousarray(img)
