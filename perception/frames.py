"""Keypoint coordinate frames (thesis 4.6.3): one frame at each end of every skeleton link.

The frame's origin is the keypoint, x points along the link to the other end; the
xy plane holds a third keypoint not on the link's line, or, for skeletons with no
such keypoint, the point cloud's principal axis across the link. y is signed
towards the third keypoint (or towards world up, then the cloud's skew), so the
frame is repeatable across instances of a class.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from joinery.errors import PerceptionError

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class KeypointFrame:
    """Frame at keypoint ``keypoint`` for link ``link``: pose (4x4, frame to world), link length S (m)."""

    keypoint: int
    link: int
    pose: np.ndarray
    length: float


def _across_from_third(origin: np.ndarray, x: np.ndarray, keypoints: np.ndarray, skip: set[int]) -> np.ndarray | None:
    for index, point in enumerate(keypoints):
        if index in skip:
            continue
        offset = point - origin
        across = offset - x * (offset @ x)
        if np.linalg.norm(across) > 1e-3 * max(np.linalg.norm(offset), 1e-9):
            return across / np.linalg.norm(across)
    return None


def _across_from_cloud(origin: np.ndarray, x: np.ndarray, cloud: np.ndarray | None) -> np.ndarray:
    if cloud is None or len(cloud) < 3:
        raise PerceptionError("a two-keypoint skeleton needs the object's point cloud to orient its frames")
    centred = cloud - cloud.mean(axis=0)
    flat = centred - np.outer(centred @ x, x)
    _, _, axes = np.linalg.svd(flat, full_matrices=False)
    across = axes[0] - x * (axes[0] @ x)
    across /= np.linalg.norm(across)
    if abs(across @ UP) > 1e-3:
        return across * np.sign(across @ UP)
    return across * (np.sign(np.sum((flat @ across) ** 3)) or 1.0)


def link_frames(keypoints: np.ndarray, links: Sequence[tuple[int, int]],
                cloud: np.ndarray | None = None) -> tuple[KeypointFrame, ...]:
    """Frames at both ends of every link of the skeleton."""
    keypoints = np.asarray(keypoints, dtype=float)
    frames = []
    for link, (a, b) in enumerate(links):
        for origin_index, other_index in ((a, b), (b, a)):
            origin = keypoints[origin_index]
            along = keypoints[other_index] - origin
            length = float(np.linalg.norm(along))
            if length < 1e-6:
                raise PerceptionError(f"link {link} joins keypoints {a} and {b} at the same place")
            x = along / length
            y = _across_from_third(origin, x, keypoints, {a, b})
            if y is None:
                y = _across_from_cloud(origin, x, cloud)
            pose = np.eye(4)
            pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, np.cross(x, y), origin
            frames.append(KeypointFrame(origin_index, link, pose, length))
    return tuple(frames)
