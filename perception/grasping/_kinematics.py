"""Forward kinematics of a hand's joint tree, vectorised over configurations.

Poses are 4x4 homogeneous matrices (batched: (S, 4, 4)) in the base link's frame;
lengths in metres, angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

MOVING = ("revolute", "continuous", "prismatic")
"""The joint types a hand may actuate; ``fixed`` joints are rigid."""


@dataclass(frozen=True)
class Joint:
    """A URDF joint: ``origin`` (parent link to joint frame), unit ``axis`` in the joint frame,
    ``index`` into the hand's actuated joints (None: held at zero)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float]
    index: int | None


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations (S, 3, 3) by ``angles`` (S,) about unit ``axis``."""
    return Rotation.from_rotvec(np.asarray(angles, dtype=float)[:, None] * axis).as_matrix().reshape(-1, 3, 3)


def link_poses(base_link: str, joints: tuple[Joint, ...], q: np.ndarray) -> dict[str, np.ndarray]:
    """Each link's pose (S, 4, 4) in the base link's frame at S joint configurations q (S, J);
    ``joints`` ordered parents before children."""
    count = len(q)
    poses = {base_link: np.broadcast_to(np.eye(4), (count, 4, 4)).copy()}
    for joint in joints:
        parent = poses[joint.parent] @ joint.origin
        if joint.index is None:
            poses[joint.child] = parent
            continue
        motion = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
        value = q[:, joint.index]
        if joint.kind == "prismatic":
            motion[:, :3, 3] = value[:, None] * joint.axis
        else:
            motion[:, :3, :3] = axis_rotations(joint.axis, value)
        poses[joint.child] = parent @ motion
    return poses
