"""Closed solid primitives for building object families (metres, outward triangles)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .mesh import Mesh


def lathe(profile: ArrayLike, segments: int = 48) -> Mesh:
    """Solid of revolution about z from a profile of (radius, z) points.

    The profile runs from the axis back to the axis (first and last radius 0)
    counter-clockwise in the (r, z) half plane, so the solid is closed: a cup is
    (0, 0) → (R, 0) → (R, H) → (R - t, H) → (R - t, b) → (0, b).
    """
    profile = np.asarray(profile, dtype=float)
    if profile[0, 0] != 0 or profile[-1, 0] != 0:
        raise ValueError("a lathe profile must start and end on the axis (radius 0)")
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring_index: list[list[int]] = []
    vertices: list[tuple[float, float, float]] = []
    for radius, z in profile:
        if radius == 0:
            ring_index.append([len(vertices)] * segments)
            vertices.append((0.0, 0.0, z))
        else:
            ring_index.append(list(range(len(vertices), len(vertices) + segments)))
            vertices.extend(zip(radius * np.cos(angles), radius * np.sin(angles), np.full(segments, z), strict=True))
    return Mesh.solid(np.array(vertices), lathe_triangles(ring_index))


def lathe_triangles(rings: Sequence[Sequence[int] | np.ndarray]) -> np.ndarray:
    """Outward triangles joining consecutive rings of vertex indices (an axis vertex is a ring
    of one index repeated), skipping the degenerate ones at the axis: the layout of :func:`lathe`."""
    triangles = []
    for lower, upper in itertools.pairwise(rings):
        segments = len(lower)
        for k in range(segments):
            k1 = (k + 1) % segments
            a, b, c, d = lower[k], lower[k1], upper[k1], upper[k]
            if a != b:
                triangles.append((a, b, c))
            if c != d:
                triangles.append((a, c, d))
    return np.array(triangles)


def _frames(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parallel-transport normal and binormal along a polyline."""
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    seed = np.array([0.0, 0.0, 1.0]) if abs(tangents[0][2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.cross(tangents[0], seed)
    normal /= np.linalg.norm(normal)
    normals = [normal]
    for t in tangents[1:]:
        normal = normal - t * (normal @ t)
        normal /= np.linalg.norm(normal)
        normals.append(normal)
    transported = np.array(normals)
    return transported, np.cross(tangents, transported)


def tube(path: ArrayLike, radius: ArrayLike, segments: int = 24,
         squash: float = 1.0) -> Mesh:
    """Capped tube of (per-point) ``radius`` swept along a polyline of at least two points.

    ``squash`` scales the cross-section along the binormal (an elliptic handle).
    """
    path = np.asarray(path, dtype=float)
    radii = np.broadcast_to(np.asarray(radius, dtype=float), (len(path),))
    normals, binormals = _frames(path)
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    rings = (path[:, None, :] + radii[:, None, None] * (
        np.cos(angles)[None, :, None] * normals[:, None, :]
        + squash * np.sin(angles)[None, :, None] * binormals[:, None, :]))
    vertices = np.concatenate([rings.reshape(-1, 3), path[[0, -1]]])
    return Mesh.solid(vertices, tube_triangles(len(path), segments))


def tube_triangles(rings: int, segments: int) -> np.ndarray:
    """Outward triangles of a capped tube whose vertices are ``rings`` rings of ``segments``
    vertices and then the centres of its first and last cap: the layout of :func:`tube`."""
    k = np.arange(segments)
    k1 = (k + 1) % segments
    sides = []
    for i in range(rings - 1):
        a, b = i * segments + k, i * segments + k1
        sides.append(np.stack([np.stack([a, b, b + segments], 1), np.stack([a, b + segments, a + segments], 1)],
                              1).reshape(-1, 3))
    start, end, last = rings * segments, rings * segments + 1, (rings - 1) * segments
    caps = np.stack([np.stack([np.full(segments, start), k1, k], 1),
                     np.stack([np.full(segments, end), last + k, last + k1], 1)], 1).reshape(-1, 3)
    return np.concatenate(sides + [caps])


def box(size: ArrayLike, centre: ArrayLike = (0, 0, 0)) -> Mesh:
    """Axis-aligned box of full extents ``size`` about ``centre``."""
    half = np.asarray(size, dtype=float) / 2
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    vertices = corners * half + np.asarray(centre, dtype=float)
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in faces for t in ((a, b, c), (a, c, d))]
    return Mesh.solid(vertices, np.array(triangles))


def ellipsoid(radii: tuple[float, float, float], centre: tuple[float, float, float] = (0, 0, 0),
              segments: int = 32) -> Mesh:
    """Ellipsoid with semi-axes ``radii`` about ``centre``."""
    polar = np.linspace(np.pi, 0, segments // 2 + 1)
    profile = np.stack([np.sin(polar), np.cos(polar)], axis=1)
    profile[[0, -1], 0] = 0.0
    sphere = lathe(profile, segments)
    return Mesh(sphere.vertices * np.asarray(radii) + np.asarray(centre, dtype=float), sphere.triangles,
                sphere.parts, sphere.solids, sphere.part_names)
