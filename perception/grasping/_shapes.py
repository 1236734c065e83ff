"""Collision shapes of a hand's links in numpy: boxes and meshes as convex polytopes, spheres,
cylinders and capsules; point-inside tests, support and farthest distances, outlines.
Every shape is given in its link's frame (metres)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Shape:
    """One collision shape in its link's frame.

    ``kind`` is ``box`` or ``mesh`` (a convex polytope: ``planes`` (F, 4) with n·x + d <= 0
    inside and ``vertices`` (V, 3)), ``sphere`` (``centre``, ``radius``), ``cylinder`` or
    ``capsule`` (``centre``, unit ``axis``, ``radius``, ``half_length``: half the length of the
    cylinder, or of the capsule's segment). ``bound`` is the radius of a sphere about ``centre``
    holding the shape.
    """

    kind: str
    centre: np.ndarray
    bound: float
    planes: np.ndarray | None = None
    vertices: np.ndarray | None = None
    axis: np.ndarray | None = None
    radius: float = 0.0
    half_length: float = 0.0

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points (M, 3), in the link frame, lie inside the shape grown by ``margin`` (M,)."""
        if self.planes is not None:
            # the bounding box's six planes first, then the faces a block at a time on the points left
            alive = np.flatnonzero(np.all(np.abs(points - self.centre) <= self.half + margin, axis=1))
            for start in range(0, len(self.planes), 16):
                if not alive.size:
                    break
                block = self.planes[start:start + 16]
                alive = alive[np.all(points[alive] @ block[:, :3].T <= margin - block[:, 3], axis=1)]
            result = np.zeros(len(points), dtype=bool)
            result[alive] = True
            return result
        offset = points - self.centre
        if self.kind == "sphere":
            return np.einsum("ij,ij->i", offset, offset) <= (self.radius + margin) ** 2
        along = offset @ self.axis
        if self.kind == "capsule":
            offset = offset - np.clip(along, -self.half_length, self.half_length)[:, None] * self.axis
            return np.einsum("ij,ij->i", offset, offset) <= (self.radius + margin) ** 2
        radial = np.einsum("ij,ij->i", offset, offset) - along**2
        return (np.abs(along) <= self.half_length + margin) & (radial <= (self.radius + margin) ** 2)

    @cached_property
    def half(self) -> np.ndarray:
        """Half the size of the polytope's axis-aligned bounds in the link frame, about ``centre``."""
        return np.max(np.abs(self.vertices - self.centre), axis=0)

    def support(self, directions: np.ndarray) -> np.ndarray:
        """max over the shape of u·x for unit directions u (S, 3) in the link frame (S,)."""
        if self.vertices is not None:
            return np.max(directions @ self.vertices.T, axis=1)
        centre = directions @ self.centre
        if self.kind == "sphere":
            return centre + self.radius
        along = directions @ self.axis
        if self.kind == "capsule":
            return centre + self.half_length * np.abs(along) + self.radius
        return centre + self.half_length * np.abs(along) + self.radius * np.sqrt(np.clip(1 - along**2, 0, None))

    def farthest(self, points: np.ndarray) -> np.ndarray:
        """The largest distance from each point (S, 3), in the link frame, to the shape (S,)."""
        if self.vertices is not None:
            return np.max(np.linalg.norm(points[:, None, :] - self.vertices, axis=2), axis=1)
        offset = points - self.centre
        if self.kind == "sphere":
            return np.linalg.norm(offset, axis=1) + self.radius
        along = offset @ self.axis
        if self.kind == "capsule":
            return np.sqrt((np.abs(along) + self.half_length) ** 2
                           + np.einsum("ij,ij->i", offset, offset) - along**2) + self.radius
        radial = np.sqrt(np.clip(np.einsum("ij,ij->i", offset, offset) - along**2, 0, None))
        return np.sqrt((np.abs(along) + self.half_length) ** 2 + (radial + self.radius) ** 2)

    def outline(self, count: int = 24) -> np.ndarray:
        """Points on the shape's boundary for drawing (V, 3), in the link frame."""
        if self.vertices is not None:
            return self.vertices
        angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
        circle = np.stack([np.cos(angles), np.sin(angles), np.zeros(count)], axis=1)
        if self.kind == "sphere":
            rings = [circle, circle[:, [0, 2, 1]], circle[:, [2, 0, 1]]]
            return self.centre + self.radius * np.concatenate(rings)
        axis = self.axis
        assert axis is not None, f"a {self.kind} shape has an axis"
        ring = self.radius * circle @ rotation_from_z(axis).T
        ends = [self.centre + sign * self.half_length * axis for sign in (-1, 1)]
        rims = [end + ring for end in ends]
        if self.kind == "capsule":
            rims += [(ends[0] - self.radius * axis)[None], (ends[1] + self.radius * axis)[None]]
        return np.concatenate(rims)


def polytope(kind: str, vertices: np.ndarray, planes: np.ndarray, rotation: np.ndarray,
              shift: np.ndarray) -> Shape:
    """A convex polytope given in its collision frame, moved into the link frame."""
    vertices = vertices @ rotation.T + shift
    normals = planes[:, :3] @ rotation.T
    planes = np.concatenate([normals, (planes[:, 3] - normals @ shift)[:, None]], axis=1)
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    bound = float(np.max(np.linalg.norm(vertices - centre, axis=1)))
    return Shape(kind, centre, bound, planes=planes, vertices=vertices)


def rotation_from_z(axis: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis onto unit ``axis``."""
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(axis, x), axis], axis=1)
