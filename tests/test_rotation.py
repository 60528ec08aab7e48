"""The plain-float heading helpers (the controllers' form) agree with the NumPy quaternions."""

import math

import numpy as np
import pytest

from simgesture import rotation

YAWS = np.linspace(-3 * math.pi, 3 * math.pi, 25)


def test_yaw_to_quat_is_the_rotation_about_world_z():
    expected = rotation.from_axis_angle(np.array([0.0, 0.0, 1.0]), YAWS)
    floats = np.array([rotation.yaw_to_quat(float(y)) for y in YAWS])
    np.testing.assert_allclose(floats, expected, atol=1e-15)


def test_yaw_of_inverts_yaw_to_quat_up_to_a_turn():
    for yaw in YAWS:
        heading = rotation.yaw_of(*rotation.yaw_to_quat(float(yaw)))
        assert rotation.wrap_angle(heading - float(yaw)) == pytest.approx(0.0, abs=1e-12)
        assert -math.pi <= rotation.wrap_angle(float(yaw)) < math.pi


def test_yaw_of_is_the_heading_of_the_rotated_body_x_axis():
    quats = rotation.canonical(np.random.default_rng(0).normal(size=(50, 4)))
    body_x = rotation.rotate(quats, np.tile([1.0, 0.0, 0.0], (50, 1)))
    for q, x in zip(quats, body_x, strict=True):
        assert rotation.yaw_of(*map(float, q)) == pytest.approx(math.atan2(x[1], x[0]), abs=1e-12)


def test_heading_only_keeps_the_heading_and_levels_the_body():
    # yaw, pitch, roll (z-y-x, the convention yaw_of reads)
    yaw = rotation.from_axis_angle(np.array([0.0, 0.0, 1.0]), YAWS)
    tilt = rotation.multiply(
        rotation.from_axis_angle(np.array([0.0, 1.0, 0.0]), -0.2),
        rotation.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.3),
    )
    tilted = rotation.multiply(yaw, tilt)
    level = rotation.heading_only(tilted)
    np.testing.assert_allclose(np.linalg.norm(level, axis=1), 1.0, atol=1e-12)  # unit norm
    up = rotation.rotate(level, np.tile([0.0, 0.0, 1.0], (len(YAWS), 1)))
    np.testing.assert_allclose(up, np.tile([0.0, 0.0, 1.0], (len(YAWS), 1)), atol=1e-12)
    for q, expected in zip(level, YAWS, strict=True):
        heading = rotation.yaw_of(*map(float, q))
        assert rotation.wrap_angle(heading - float(expected)) == pytest.approx(0.0, abs=1e-9)
