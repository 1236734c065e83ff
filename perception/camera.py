"""Pinhole cameras: intrinsics, poses, projection and back-projection.

Camera frame as in OpenCV: x right, y down, z forward; ``pose`` maps camera to
world coordinates (4x4, metres). Depth images hold z-depth in metres, 0 where
there is no return.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Image size in pixels, focal lengths and principal point in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_hfov(width: int, height: int, hfov_deg: float) -> Intrinsics:
        """Square pixels, centred principal point, focal length f = 0.5 width / tan(HFOV/2) (Eq. 10)."""
        f = 0.5 * width / math.tan(math.radians(hfov_deg) / 2)
        return Intrinsics(width, height, f, f, (width - 1) / 2, (height - 1) / 2)

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def scaled(self, factor: float) -> Intrinsics:
        """The same camera at ``factor`` times the resolution."""
        return Intrinsics(round(self.width * factor), round(self.height * factor), self.fx * factor,
                          self.fy * factor, (self.cx + 0.5) * factor - 0.5, (self.cy + 0.5) * factor - 0.5)

    def cropped(self, left: float, top: float, side: float, size: int) -> Intrinsics:
        """The square window (left, top, side pixels) of this image resampled to size x size."""
        s = size / side
        return Intrinsics(size, size, self.fx * s, self.fy * s, (self.cx - left + 0.5) * s - 0.5,
                          (self.cy - top + 0.5) * s - 0.5)


D415 = Intrinsics.from_hfov(1280, 720, 65.0)
"""The RealSense D415 depth stream of the thesis experiments (1280 px, 65° HFOV)."""


@dataclass(frozen=True)
class Camera:
    intrinsics: Intrinsics
    pose: np.ndarray

    @property
    def extrinsic(self) -> np.ndarray:
        """World-to-camera transform (4x4)."""
        return np.linalg.inv(self.pose)

    @property
    def centre(self) -> np.ndarray:
        return self.pose[:3, 3].copy()

    def with_intrinsics(self, intrinsics: Intrinsics) -> Camera:
        return replace(self, intrinsics=intrinsics)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (N, 3) → pixel coordinates (N, 2) and z-depth (N,)."""
        local = points @ self.extrinsic[:3, :3].T + self.extrinsic[:3, 3]
        z = local[:, 2]
        k = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([k.fx * local[:, 0] / z + k.cx, k.fy * local[:, 1] / z + k.cy], axis=1)
        return uv, z

    def rays(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) → ray origins (N, 3) and unit directions (N, 3) in the world."""
        k = self.intrinsics
        local = np.stack([(uv[:, 0] - k.cx) / k.fx, (uv[:, 1] - k.cy) / k.fy, np.ones(len(uv))], axis=1)
        directions = local @ self.pose[:3, :3].T
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        return np.broadcast_to(self.centre, directions.shape).copy(), directions

    def back_project(self, depth: np.ndarray) -> np.ndarray:
        """Depth image (H, W) → world points (H, W, 3) (meaningless where depth is 0)."""
        k = self.intrinsics
        v, u = np.mgrid[0:depth.shape[0], 0:depth.shape[1]]
        local = np.stack([(u - k.cx) / k.fx * depth, (v - k.cy) / k.fy * depth, depth], axis=-1)
        return local @ self.pose[:3, :3].T + self.pose[:3, 3]


WORLD_UP = np.array([0.0, 0.0, 1.0])
"""The world's up direction, +z (read-only): :func:`look_at`'s default image-up."""
WORLD_UP.flags.writeable = False


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = WORLD_UP) -> np.ndarray:
    """Camera-to-world pose at ``eye`` looking at ``target`` with image-up towards ``up``."""
    eye, target = np.asarray(eye, dtype=float), np.asarray(target, dtype=float)
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross(forward, np.array([1.0, 0.0, 0.0]))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, eye
    return pose


def orbit(target: np.ndarray, distance: float, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Pose on a sphere about ``target`` (azimuth from +x, elevation above the xy plane) looking at it."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    offset = distance * np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    return look_at(np.asarray(target, dtype=float) + offset, target)
