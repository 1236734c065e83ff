"""Keypoint coordinate frames (thesis 4.6.3): one frame at each end of every skeleton link.

The frame's origin is the keypoint, x points along the link to the other end; the
xy plane holds a third keypoint well off the link's line (at least ``OFF_LINE``
link lengths: a nearly collinear keypoint would flip the frame from one instance
to the next), or, without such a keypoint, the point cloud's principal axis
across the link. y is signed towards the third keypoint (or towards world up, then
the cloud's skew), so the frame is repeatable across instances of a class.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from joinery.errors import PerceptionError

UP = np.array([0.0, 0.0, 1.0])

OFF_LINE = 0.1
"""How far off a link's line (in link lengths) a third keypoint must be to orient its frames."""


@dataclass(frozen=True)
class KeypointFrame:
    """Frame at keypoint ``keypoint`` for link ``link``: pose (4x4, frame to world), link length S (m)."""

    keypoint: int
    link: int
    pose: np.ndarray
    length: float


def _across_from_third(origin: np.ndarray, x: np.ndarray, length: float, keypoints: np.ndarray,
                       skip: set[int]) -> np.ndarray | None:
    """Unit direction across the link towards a well-off-line keypoint: the first (in
    keypoint order) at least half as far off the link's line as the farthest, which must
    be ``OFF_LINE`` link lengths off it; None when no keypoint is."""
    offsets = keypoints - origin
    across = offsets - np.outer(offsets @ x, x)
    distance = np.linalg.norm(across, axis=1)
    distance[list(skip)] = 0.0
    farthest = distance.max(initial=0.0)
    if farthest < OFF_LINE * length:
        return None
    chosen = int(np.flatnonzero(distance >= 0.5 * farthest)[0])
    return across[chosen] / distance[chosen]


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
            y = _across_from_third(origin, x, length, keypoints, {a, b})
            if y is None:
                y = _across_from_cloud(origin, x, cloud)
            pose = np.eye(4)
            pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, np.cross(x, y), origin
            frames.append(KeypointFrame(origin_index, link, pose, length))
    return tuple(frames)
