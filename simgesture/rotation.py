"""Rotations: unit quaternions in (w, x, y, z) order, and headings (rotations about world z).

Two forms, for two callers:
- plain Python floats (``wrap_angle``, ``yaw_of``, ``yaw_to_quat``) for the vehicles'
  per-step control, where NumPy's per-call overhead on a handful of numbers would dominate
  (see ``simgesture.envs.controllers``);
- vectorised NumPy (the rest), on the last axis of length 4 (quaternions) or 3 (vectors), for
  whole sensor streams.
"""

from __future__ import annotations

import math

import numpy as np

# ---- plain floats -------------------------------------------------------------------------


def wrap_angle(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_of(qw: float, qx: float, qy: float, qz: float) -> float:
    """Heading (rotation about world z) of a unit quaternion (w, x, y, z)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def yaw_to_quat(yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` about world z."""
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


# ---- NumPy, vectorised --------------------------------------------------------------------


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b (broadcasting)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def from_axis_angle(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about unit ``axis`` (3,)."""
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * np.asarray(axis, dtype=float)], axis=-1)


def heading_only(q: np.ndarray) -> np.ndarray:
    """The rotations about world z alone of unit quaternions ``q`` (..., 4), w-first: their
    headings, roll and pitch taken out."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v expressed after rotation by q: q ⊗ (0, v) ⊗ q*."""
    pure = np.concatenate([np.zeros((*np.shape(v)[:-1], 1)), v], axis=-1)
    return multiply(multiply(q, pure), conjugate(q))[..., 1:]


def canonical(q: np.ndarray) -> np.ndarray:
    """Unit norm, with w ≥ 0 (q and -q are the same rotation)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)


def integrate_body_rates(q0: np.ndarray, rates: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Orientation after applying body angular rates (N, 3) for intervals dt (N,) from q0."""
    out = np.empty((len(rates) + 1, 4))
    out[0] = q0
    angle = np.linalg.norm(rates, axis=1) * dt
    axis = np.divide(
        rates,
        np.linalg.norm(rates, axis=1, keepdims=True),
        out=np.zeros_like(rates),
        where=angle[:, None] > 0,
    )
    steps = from_axis_angle(axis, angle)
    for i, step in enumerate(steps):
        out[i + 1] = multiply(out[i], step)
    return out
