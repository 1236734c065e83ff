"""Rigid transforms (SE3) as frozen values; translations in metres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``rotation`` row-major 3x3, ``translation`` in metres."""

    rotation: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @staticmethod
    def from_matrix(matrix: np.ndarray) -> Pose:
        m = np.asarray(matrix, dtype=float)
        return Pose(tuple(float(v) for v in m[:3, :3].reshape(9)),
                    (float(m[0, 3]), float(m[1, 3]), float(m[2, 3])))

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
        m = np.eye(4)
        m[:3, :3] = np.asarray(self.rotation).reshape(3, 3)
        m[:3, 3] = self.translation
        return m

    def __matmul__(self, other: Pose) -> Pose:
        return Pose.from_matrix(self.matrix() @ other.matrix())

    def inverse(self) -> Pose:
        """The inverse rigid transform."""
        m = self.matrix()
        out = np.eye(4)
        out[:3, :3] = m[:3, :3].T
        out[:3, 3] = -m[:3, :3].T @ m[:3, 3]
        return Pose.from_matrix(out)

    def flipped_about_x(self) -> Pose:
        """The same frame turned over about its own x axis (y and z reversed)."""
        return self @ Pose((1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0))

    def axis(self, index: int) -> np.ndarray:
        """Column ``index`` of the rotation: the frame's x (0), y (1) or z (2) axis."""
        return np.asarray(self.rotation).reshape(3, 3)[:, index]

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.translation)

    def shifted(self, offset: np.ndarray) -> Pose:
        """The same orientation moved by ``offset`` given in the parent frame."""
        return Pose(self.rotation, tuple(float(v) for v in self.position + np.asarray(offset, float)))  # type: ignore[arg-type]

    def quaternion_xyzw(self) -> tuple[float, float, float, float]:
        x, y, z, w = Rotation.from_matrix(np.asarray(self.rotation).reshape(3, 3)).as_quat()
        return (float(x), float(y), float(z), float(w))

    def as_dict(self) -> dict[str, list[float]]:
        return {"position": [round(v, 6) for v in self.translation],
                "quaternion_xyzw": [round(v, 6) for v in self.quaternion_xyzw()]}


def pose_error(actual: Pose, target: Pose) -> tuple[float, float]:
    """Position error (m) and rotation angle (rad) between two poses."""
    distance = float(np.linalg.norm(actual.position - target.position))
    relative = np.asarray(actual.rotation).reshape(3, 3).T @ np.asarray(target.rotation).reshape(3, 3)
    angle = float(np.arccos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0)))
    return distance, angle
