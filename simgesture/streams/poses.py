"""Whole-body poses of the operator model as drive vectors: arm angles from degrees, hand
shapes, the rest pose, mirror images and the index of a named joint. Angles follow the
conventions documented in assets/operator/operator.xml."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from simgesture.streams.operator import (
    ARM,
    ARM_JOINTS,
    FINGER_JOINTS,
    FINGERS,
    LIMB,
    NUM_JOINTS,
    TORSO,
)

DEG = math.pi / 180.0


def arm(
    flex: float = 0,
    abd: float = 0,
    rot: float = 0,
    elbow: float = 0,
    pron: float = 0,
    wflex: float = 0,
    wdev: float = 0,
) -> np.ndarray:
    """Arm joint angles (radians) from degrees: shoulder flexion, abduction, internal
    rotation, elbow flexion, pronation, wrist flexion, radial deviation."""
    return np.array([flex, abd, rot, elbow, pron, wflex, wdev]) * DEG


# Hand shapes: flexion (degrees) of thumb, index, middle-to-little.
HANDS = {
    "open": (0.0, 0.0, 0.0),
    "relaxed": (15.0, 25.0, 30.0),
    "fist": (60.0, 95.0, 95.0),
    "point": (60.0, 0.0, 95.0),
    "thumb_down": (0.0, 95.0, 95.0),
    "l_frame": (0.0, 0.0, 95.0),
}


def pose(
    right_arm: np.ndarray,
    right_hand: str,
    left_arm: np.ndarray,
    left_hand: str,
    torso: Sequence[float] = (0.0, 0.0, 0.0),
) -> np.ndarray:
    """A whole-body pose: the drive vector (23,) in radians."""
    q = np.zeros(NUM_JOINTS)
    q[TORSO] = np.asarray(torso) * DEG
    q[ARM["right"]], q[ARM["left"]] = right_arm, left_arm
    q[FINGERS["right"]] = np.asarray(HANDS[right_hand]) * DEG
    q[FINGERS["left"]] = np.asarray(HANDS[left_hand]) * DEG
    return q


REST_ARM = arm(0, 6, 0, 12, 10)
REST = pose(REST_ARM, "relaxed", REST_ARM, "relaxed")


def mirror(q: np.ndarray) -> np.ndarray:
    """The mirror-image pose(s): arms swapped; torso roll and yaw negated (last axis = joints)."""
    out = np.array(q, copy=True)
    out[..., LIMB["right"]], out[..., LIMB["left"]] = q[..., LIMB["left"]], q[..., LIMB["right"]]
    out[..., 0] *= -1.0
    out[..., 2] *= -1.0
    return out


def joint(side: str, name: str) -> int:
    """Index of an arm or finger joint in the drive vector."""
    if name in ARM_JOINTS:
        return ARM[side].start + ARM_JOINTS.index(name)
    return FINGERS[side].start + FINGER_JOINTS.index(name)
