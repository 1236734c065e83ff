"""Volumes of closed solids and of convex hulls, and how far a hull bulges out of its solid."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..mesh import Mesh, points_tensor


def solid_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Signed volume (m³) of a closed triangle mesh (positive when its faces point outward)."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def hull_volume(points: np.ndarray) -> float:
    """Volume (m³) of the points' convex hull; 0 for flat or too few points."""
    try:
        return float(ConvexHull(points).volume)
    except QhullError:
        return 0.0


def outside_reach(vertices: np.ndarray, triangles: np.ndarray) -> Callable[[np.ndarray], float]:
    """For pieces of one closed solid: how far (m) a piece's hull reaches outside the solid,
    measured at the centres and edge midpoints of the hull's facets."""
    scene = Mesh.solid(vertices, triangles).raycasting_scene()

    def reach(points: np.ndarray) -> float:
        try:
            corners = points[ConvexHull(points).simplices]
        except QhullError:
            return 0.0
        probes = np.concatenate([corners.mean(axis=1), (corners + np.roll(corners, 1, axis=1)).reshape(-1, 3) / 2])
        distance = scene.compute_signed_distance(points_tensor(probes)).numpy()
        return float(max(0.0, distance.max()))

    return reach
