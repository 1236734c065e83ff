"""Rigid transforms (SE3) as frozen values, shared by every layer; translations in metres.

Quaternions are ``(x, y, z, w)`` as pybullet has them. The conversions are closed
forms (Shepperd's branch choice for matrix → quaternion, exact for half turns):
they run inside control loops, where a general-purpose conversion per call costs
a run a large share of its speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``rotation`` row-major 3x3, ``translation`` in metres."""

    rotation: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @staticmethod
    def from_matrix(matrix: np.ndarray) -> Pose:
        """From a 4x4 homogeneous matrix."""
        m = np.asarray(matrix, dtype=float)
        return Pose(tuple(float(v) for v in m[:3, :3].reshape(9)),
                    (float(m[0, 3]), float(m[1, 3]), float(m[2, 3])))

    @staticmethod
    def from_rotation(rotation: np.ndarray, translation: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)) -> Pose:
        """From a 3x3 rotation matrix and a translation (m)."""
        r = np.asarray(rotation, dtype=float).reshape(9)
        x, y, z = (float(v) for v in translation)
        return Pose(tuple(float(v) for v in r), (x, y, z))

    @staticmethod
    def from_quaternion(position: Sequence[float] | np.ndarray, quaternion: Sequence[float] | np.ndarray) -> Pose:
        """From a position (m) and an ``(x, y, z, w)`` quaternion (pybullet's convention)."""
        return Pose.from_rotation(quaternion_matrix(quaternion), position)

    @staticmethod
    def from_axes(x: np.ndarray, z: np.ndarray, origin: np.ndarray) -> Pose:
        """Frame with unit ``x`` and ``z`` axes (y = z × x) at ``origin`` (metres)."""
        x = np.asarray(x, float) / np.linalg.norm(x)
        z = np.asarray(z, float) / np.linalg.norm(z)
        y = np.cross(z, x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, origin
        return Pose.from_matrix(m)

    @staticmethod
    def translation_only(x: float, y: float, z: float) -> Pose:
        return Pose(translation=(x, y, z))

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = np.asarray(self.rotation).reshape(3, 3)
        m[:3, 3] = self.translation
        return m

    @property
    def rotation_matrix(self) -> np.ndarray:
        """The 3x3 rotation matrix."""
        return np.asarray(self.rotation).reshape(3, 3)

    def __matmul__(self, other: Pose) -> Pose:
        return Pose.from_matrix(self.matrix() @ other.matrix())

    def inverse(self) -> Pose:
        """The inverse rigid transform."""
        m = self.matrix()
        out = np.eye(4)
        out[:3, :3] = m[:3, :3].T
        out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
        return Pose.from_matrix(out)

    def transform(self, points: np.ndarray) -> np.ndarray:
        """Points (N x 3, or one point) given in this frame, expressed in the parent frame."""
        return np.asarray(points, float) @ self.rotation_matrix.T + self.position

    def flipped_about_x(self) -> Pose:
        """The same frame turned over about its own x axis (y and z reversed)."""
        return self @ Pose((1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0))

    def axis(self, index: int) -> np.ndarray:
        """Column ``index`` of the rotation: the frame's x (0), y (1) or z (2) axis."""
        return self.rotation_matrix[:, index]

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.translation)

    def shifted(self, offset: np.ndarray) -> Pose:
        """The same orientation moved by ``offset`` given in the parent frame."""
        x, y, z = (float(v) for v in self.position + np.asarray(offset, float))
        return Pose(self.rotation, (x, y, z))

    def quaternion_xyzw(self) -> tuple[float, float, float, float]:
        """The rotation as a unit ``(x, y, z, w)`` quaternion with w >= 0."""
        return matrix_quaternion(self.rotation)

    def to_pybullet(self) -> tuple[list[float], list[float]]:
        """Position and ``(x, y, z, w)`` quaternion as pybullet's functions take them."""
        return list(self.translation), list(self.quaternion_xyzw())

    def as_dict(self) -> dict[str, list[float]]:
        return {"position": [round(v, 6) for v in self.translation],
                "quaternion_xyzw": [round(v, 6) for v in self.quaternion_xyzw()]}


def quaternion_matrix(quaternion: Sequence[float] | np.ndarray) -> np.ndarray:
    """The 3x3 rotation of an ``(x, y, z, w)`` quaternion (normalised first)."""
    x, y, z, w = (float(v) for v in quaternion)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise ValueError("a zero quaternion is no rotation")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_quaternion(rotation: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
    """The ``(x, y, z, w)`` quaternion (w >= 0) of a rotation matrix (3x3, or row-major 9).

    Shepperd's method: the largest of w², x², y², z² is taken from the diagonal and the
    others from the off-diagonal sums and differences, so half turns (w = 0) are exact.
    """
    r = [float(v) for v in np.asarray(rotation, dtype=float).reshape(9)]
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = r
    trace = m00 + m11 + m22
    if trace >= max(m00, m11, m22):
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m11 - m00 - m22, 0.0))
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + m22 - m00 - m11, 0.0))
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    n = math.sqrt(sum(v * v for v in q))
    sign = -1.0 if q[3] < 0 else 1.0
    x, y, z, w = (sign * v / n for v in q)
    return (x, y, z, w)


def pose_error(actual: Pose, target: Pose) -> tuple[float, float]:
    """Position error (m) and rotation angle (rad) between two poses."""
    distance = float(np.linalg.norm(actual.position - target.position))
    relative = actual.rotation_matrix.T @ target.rotation_matrix
    angle = float(np.arccos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0)))
    return distance, angle
