"""Triangle meshes made of closed solids, each triangle labelled with its object part.

Units are metres. A mesh is a union of closed, outward-oriented solids that may
overlap (a cup's handle dips into its wall); ``solids`` says which solid every
triangle belongs to, so that ground truth can drop surface buried inside another
solid. Pure numpy; ``to_open3d`` converts for ray casting.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """Vertices (N, 3), triangles (M, 3) counter-clockwise seen from outside,
    the part index (M,) of every triangle into ``part_names`` and its solid index (M,)."""

    vertices: np.ndarray
    triangles: np.ndarray
    parts: np.ndarray
    solids: np.ndarray
    part_names: tuple[str, ...]

    @staticmethod
    def solid(vertices: np.ndarray, triangles: np.ndarray) -> Mesh:
        """One closed solid with a single unnamed part."""
        triangles = np.asarray(triangles, dtype=np.int64)
        zeros = np.zeros(len(triangles), dtype=np.int64)
        return Mesh(np.asarray(vertices, dtype=float), triangles, zeros, zeros.copy(), ("",))

    @staticmethod
    def from_parts(parts: Mapping[str, Sequence[Mesh]]) -> Mesh:
        """Join solids into one mesh; every solid of ``parts[name]`` gets part ``name``."""
        vertices, triangles, labels, solids = [], [], [], []
        offset = solid_count = 0
        for index, pieces in enumerate(parts.values()):
            for piece in pieces:
                vertices.append(piece.vertices)
                triangles.append(piece.triangles + offset)
                labels.append(np.full(len(piece.triangles), index, dtype=np.int64))
                solids.append(piece.solids + solid_count)
                offset += len(piece.vertices)
                solid_count += int(piece.solids.max()) + 1
        return Mesh(np.concatenate(vertices), np.concatenate(triangles), np.concatenate(labels),
                    np.concatenate(solids), tuple(parts))

    @staticmethod
    def joined(meshes: Sequence[Mesh]) -> Mesh:
        """Several meshes as one, each keeping its parts (renumbered; names in order) and solids."""
        vertices, triangles, parts, solids = [], [], [], []
        names: list[str] = []
        offset = solid_count = 0
        for mesh in meshes:
            vertices.append(mesh.vertices)
            triangles.append(mesh.triangles + offset)
            parts.append(mesh.parts + len(names))
            solids.append(mesh.solids + solid_count)
            names.extend(mesh.part_names)
            offset += len(mesh.vertices)
            solid_count += int(mesh.solids.max()) + 1
        return Mesh(np.concatenate(vertices), np.concatenate(triangles), np.concatenate(parts),
                    np.concatenate(solids), tuple(names))

    def transformed(self, transform: np.ndarray) -> Mesh:
        """The mesh moved by a 4x4 rigid transform."""
        moved = self.vertices @ transform[:3, :3].T + transform[:3, 3]
        return Mesh(moved, self.triangles, self.parts, self.solids, self.part_names)

    def scaled(self, factors: Sequence[float]) -> Mesh:
        """The mesh scaled per axis about the origin (orientation kept)."""
        return Mesh(self.vertices * np.asarray(factors, dtype=float), self.triangles, self.parts,
                    self.solids, self.part_names)

    def triangle_areas(self) -> np.ndarray:
        a, b, c = (self.vertices[self.triangles[:, i]] for i in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    def triangle_normals(self) -> np.ndarray:
        a, b, c = (self.vertices[self.triangles[:, i]] for i in range(3))
        n = np.cross(b - a, c - a)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-15)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def diagonal(self) -> float:
        """Length of the axis-aligned bounding box's diagonal."""
        low, high = self.bounds()
        return float(np.linalg.norm(high - low))

    def sample_surface(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Area-uniform surface samples: points (count, 3), normals, triangle indices."""
        areas = self.triangle_areas()
        chosen = rng.choice(len(areas), size=count, p=areas / areas.sum())
        u, v = rng.random(count), rng.random(count)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        a, b, c = (self.vertices[self.triangles[chosen, i]] for i in range(3))
        points = a + u[:, None] * (b - a) + v[:, None] * (c - a)
        return points, self.triangle_normals()[chosen], chosen

    def to_open3d(self):
        """The mesh as an ``open3d.t.geometry.TriangleMesh`` (float32, int32)."""
        import open3d as o3d

        mesh = o3d.t.geometry.TriangleMesh()
        mesh.vertex.positions = o3d.core.Tensor(self.vertices.astype(np.float32))
        mesh.triangle.indices = o3d.core.Tensor(self.triangles.astype(np.int32))
        return mesh

    def raycasting_scene(self):
        """An ``open3d.t.geometry.RaycastingScene`` holding the mesh (distances, ray casts)."""
        import open3d as o3d

        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(self.to_open3d())
        return scene


def points_tensor(points: np.ndarray):
    """Points (N, 3) as the float32 ``open3d.core.Tensor`` that ray-casting queries take."""
    from ._open3d import tensor

    return tensor(np.ascontiguousarray(points, dtype=np.float32))
