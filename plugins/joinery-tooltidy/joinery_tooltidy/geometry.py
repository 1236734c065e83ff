"""Plane geometry of footprints: convex outlines in the table plane (metres).

A polygon is an (N, 2) array of vertices in counter-clockwise order. Outlines are
convex hulls of a mesh's vertices projected onto the table (z = 0); a pocket is an
outline grown by a clearance.
"""

from __future__ import annotations

import math

import numpy as np


def convex_hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise, no repeated vertex) of (N, 2) points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points)[:, :2]})
    if len(pts) < 3:
        return np.array(pts, dtype=float)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    upper: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def grown(polygon: np.ndarray, margin: float, samples: int = 24) -> np.ndarray:
    """``polygon`` grown outwards by at least ``margin`` (m): the hull of a circle of radius
    ``margin / cos(pi / samples)`` around every vertex (so the inscribed circle has radius ``margin``)."""
    radius = margin / math.cos(math.pi / samples)
    angles = np.linspace(0.0, 2 * math.pi, samples, endpoint=False)
    ring = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return convex_hull((polygon[:, None, :] + ring[None, :, :]).reshape(-1, 2))


def placed(polygon: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
    """``polygon`` rotated by ``yaw`` (rad) about the origin, then moved to (x, y)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return polygon @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def area(polygon: np.ndarray) -> float:
    """Area (m²) of a counter-clockwise polygon."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _axes(polygon: np.ndarray) -> np.ndarray:
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)


def outside(polygon: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Distance (N,) of points (N, 2) outside the convex counter-clockwise ``polygon`` along its edge
    normals (negative inside: the depth below the nearest edge)."""
    normals = _axes(polygon)
    return np.max(xy @ normals.T - np.einsum("ij,ij->i", normals, polygon)[None, :], axis=1)


def gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest separation (m) of two convex polygons along an edge normal of either
    (separating-axis test): positive when they are apart by at least that much, zero or
    negative when they touch or overlap."""
    best = -math.inf
    for axis in np.concatenate([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        best = max(best, float(pb.min() - pa.max()), float(pa.min() - pb.max()))
    return best


def clearance_inside(inner: np.ndarray, outer: np.ndarray) -> float:
    """The smallest distance (m) from a vertex of ``inner`` to the boundary of the convex
    ``outer``, negative when a vertex lies outside it."""
    return -float(outside(outer, inner).max())


def inside_rectangle(polygon: np.ndarray, centre: tuple[float, float], size: tuple[float, float],
                     margin: float = 0.0) -> bool:
    """Whether ``polygon`` lies in the axis-aligned rectangle (centre, size), ``margin`` (m) from its edges."""
    low = np.array(centre) - np.array(size) / 2 + margin
    high = np.array(centre) + np.array(size) / 2 - margin
    return bool(np.all(polygon >= low) and np.all(polygon <= high))
