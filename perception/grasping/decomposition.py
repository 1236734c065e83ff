"""Convex decomposition of a mesh's closed solids, and the cached OBJ of its pieces.

Every closed solid of the mesh (object frame, metres) is one hull when it is nearly convex
(hull volume / solid volume below ``max_ratio``, and no part of the hull more than
:data:`MAX_BULGE` outside the solid: a gently arched handle's hull is only a little bigger,
but fills the space under the arch where a finger goes); otherwise it is split where its
structure allows an exact split:

* a tube (``primitives.tube``: rings of vertices along a path) into runs of consecutive
  rings, halving a run until each run's hull is nearly convex (by the same two tests);
* a solid of revolution (``primitives.lathe``) by cutting its (radius, height) profile
  into convex polygons and each revolved polygon into angular sectors (a cup's wall
  into wedges, its floor into one disc);
* anything else by pybullet's V-HACD, cached by a hash of the solid.

The hulls are written as one OBJ (one ``o`` object per hull) into the cache
(:mod:`.cache`) named by a hash of the mesh, so a mesh is decomposed once; pybullet
loads such a file as a compound of hulls.
"""

from __future__ import annotations

import hashlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from joinery.cache import cache_dir
from joinery.errors import PerceptionError

from ..mesh import Mesh
from ..primitives import lathe_triangles, tube_triangles
from ._meshfiles import write_obj
from ._polygons import convex_polygons
from ._solids import hull_volume, outside_reach, solid_volume
from ._vhacd import vhacd_pieces

log = logging.getLogger(__name__)

MAX_RATIO = 1.15
"""A piece is convex enough when its hull is at most this much bigger than the piece..."""
MAX_BULGE = 0.001
"""... and reaches at most this far (m) outside it."""
_VERSION = "2"
"""Bump when the decomposition changes, so that cached files are rebuilt."""


def _tube_layout(triangles: np.ndarray, count: int) -> tuple[int, int] | None:
    """(rings, segments) when a solid's local triangles are exactly those of ``primitives.tube``."""
    segments = int(np.sum(np.any(triangles == count - 2, axis=1)))
    if segments < 3 or (count - 2) % segments:
        return None
    rings = (count - 2) // segments
    if rings < 2 or not np.array_equal(tube_triangles(rings, segments), triangles):
        return None
    return rings, segments


def _tube_pieces(vertices: np.ndarray, rings: int, segments: int, max_ratio: float,
                 reach: Callable[[np.ndarray], float]) -> list[np.ndarray]:
    """Runs of consecutive rings (neighbouring runs share a ring), halved until nearly convex."""
    ring = vertices[: rings * segments].reshape(rings, segments, 3)
    start, end = vertices[-2], vertices[-1]

    def points(i: int, j: int) -> np.ndarray:
        extra = [start] * (i == 0) + [end] * (j == rings - 1)
        return np.vstack([ring[i: j + 1].reshape(-1, 3), *([np.array(extra)] if extra else [])])

    def volume(i: int, j: int) -> float:
        first = start if i == 0 else ring[i].mean(axis=0)
        last = end if j == rings - 1 else ring[j].mean(axis=0)
        local = np.vstack([ring[i: j + 1].reshape(-1, 3), first, last])
        return solid_volume(local, tube_triangles(j - i + 1, segments))

    def split(i: int, j: int) -> list[np.ndarray]:
        piece = points(i, j)
        if j - i <= 1 or (hull_volume(piece) <= max_ratio * volume(i, j) and reach(piece) <= MAX_BULGE):
            return [piece]
        middle = (i + j) // 2
        return split(i, middle) + split(middle, j)

    return split(0, rings - 1)


def _lathe_layout(vertices: np.ndarray, triangles: np.ndarray) -> tuple[list[np.ndarray], int] | None:
    """The profile blocks (vertex indices: one axis vertex or a ring) and the segment count of a
    solid made by ``primitives.lathe`` (whose first and last vertices lie on its axis), or None."""
    segments = int(np.sum(np.any(triangles == 0, axis=1)))
    axis = vertices[-1] - vertices[0]
    if segments < 3 or np.linalg.norm(axis) < 1e-9:
        return None
    axis = axis / np.linalg.norm(axis)
    offset = vertices - vertices[0]
    radial = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
    on_axis = radial <= 1e-6 * float(np.ptp(vertices, axis=0).max())
    blocks, index = [], 0
    while index < len(vertices):
        size = 1 if on_axis[index] else segments
        if index + size > len(vertices) or (size > 1 and on_axis[index: index + size].any()):
            return None
        blocks.append(np.arange(index, index + size))
        index += size
    if not np.array_equal(lathe_triangles([np.resize(block, segments) for block in blocks]), triangles):
        return None
    return blocks, segments


def _lathe_pieces(vertices: np.ndarray, blocks: list[np.ndarray], segments: int,
                  max_ratio: float) -> list[np.ndarray]:
    """Convex profile polygons revolved whole (those on the axis) or over the fewest equal
    sectors whose hull is nearly convex."""
    axis = (vertices[-1] - vertices[0]) / np.linalg.norm(vertices[-1] - vertices[0])
    heights = [float((vertices[b[0]] - vertices[0]) @ axis) for b in blocks]
    radii = [float(np.linalg.norm(vertices[b[0]] - vertices[b].mean(axis=0))) for b in blocks]
    profile = np.stack([radii, heights], axis=1)
    sin = np.sin(2 * np.pi / segments)

    def sector(polygon: list[int], indices: np.ndarray) -> np.ndarray:
        return np.vstack([vertices[blocks[i]] if len(blocks[i]) == 1 else vertices[blocks[i][indices]]
                          for i in polygon])

    pieces = []
    for polygon in convex_polygons(profile):
        x, y = profile[polygon, 0], profile[polygon, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        moment = abs(float(np.sum((x + x1) * (x * y1 - x1 * y)) / 6))   # ∫∫ r dA over the polygon
        if sum(radii[i] == 0 for i in polygon) >= 2:      # touches the axis along an edge: convex whole
            pieces.append(sector(polygon, np.arange(segments)))
            continue
        for count in [d for d in range(2, segments + 1) if segments % d == 0]:
            width = segments // count
            # a polygonal wedge of `width` segments holds width · sin(2π/S) · ∫∫ r dA
            if width == 1 or hull_volume(sector(polygon, np.arange(width + 1))) <= max_ratio * width * sin * moment:
                break
        pieces += [sector(polygon, (s * width + np.arange(width + 1)) % segments) for s in range(count)]
    return pieces


@dataclass(frozen=True)
class Decomposition:
    """Convex pieces (point sets in the object frame) of a mesh, the solid of every piece
    and how each solid was treated (``hull``, ``rings``, ``sectors`` or ``vhacd``)."""

    pieces: tuple[np.ndarray, ...]
    solids: tuple[int, ...]
    methods: tuple[str, ...]


def decompose(mesh: Mesh, max_ratio: float = MAX_RATIO, folder: Path | None = None) -> Decomposition:
    """Convex decomposition of every closed solid of ``mesh`` (see the module docstring)."""
    pieces: list[np.ndarray] = []
    solids: list[int] = []
    methods: list[str] = []
    for solid in range(int(mesh.solids.max()) + 1):
        triangles = mesh.triangles[mesh.solids == solid]
        used = np.unique(triangles)
        local = np.searchsorted(used, triangles)
        vertices = mesh.vertices[used]
        volume = solid_volume(vertices, local)
        if volume <= 0:
            raise PerceptionError(f"solid {solid} of the mesh has volume {volume:.3g} m³: not closed and outward")
        reach = outside_reach(vertices, local)
        if hull_volume(vertices) <= max_ratio * volume and reach(vertices) <= MAX_BULGE:
            found, method = [vertices], "hull"
        elif (tube := _tube_layout(local, len(used))) is not None:
            found, method = _tube_pieces(vertices, *tube, max_ratio, reach), "rings"
        else:
            found, method = [], "vhacd"
            if (lathe := _lathe_layout(vertices, local)) is not None:
                try:
                    found, method = _lathe_pieces(vertices, *lathe, max_ratio), "sectors"
                except PerceptionError as error:     # a profile the polygon split cannot cut
                    log.warning("solid %d: %s; using V-HACD instead", solid, error)
            if not found:
                found = vhacd_pieces(vertices, local, folder or cache_dir())
        pieces += found
        solids += [solid] * len(found)
        methods.append(method)
    return Decomposition(tuple(pieces), tuple(solids), tuple(methods))


def _mesh_key(mesh: Mesh, max_ratio: float) -> str:
    digest = hashlib.sha256(f"{_VERSION}:{max_ratio}".encode())
    for array in (np.round(mesh.vertices, 9).astype("<f8"), mesh.triangles.astype("<i8"), mesh.solids.astype("<i8")):
        digest.update(array.tobytes())
    return digest.hexdigest()[:24]


def body_file(mesh: Mesh, max_ratio: float = MAX_RATIO, folder: Path | None = None) -> tuple[Path, int]:
    """The OBJ of ``mesh``'s convex pieces (object frame), decomposed once and cached; with
    the number of pieces."""
    folder = folder or cache_dir()
    path = folder / f"body_{_mesh_key(mesh, max_ratio)}.obj"
    if path.is_file():
        return path, path.read_text().count("\no ") + 1
    started = time.perf_counter()
    parts = decompose(mesh, max_ratio, folder)
    shapes = []
    for points in parts.pieces:
        try:
            hull = ConvexHull(points)
        except QhullError:
            log.warning("a flat piece of %d points is left out of the body", len(points))
            continue
        kept = hull.vertices
        remap = np.full(len(points), -1)
        remap[kept] = np.arange(len(kept))
        faces = remap[hull.simplices]
        centre = points[kept].mean(axis=0)   # orient every face outward
        a, b, c = (points[kept][faces[:, i]] for i in range(3))
        flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0
        faces[flip] = faces[flip][:, ::-1]
        shapes.append((points[kept], faces))
    write_obj(path, shapes)
    log.info("decomposed a mesh of %d solids into %d convex pieces (%s) in %.3f s", int(mesh.solids.max()) + 1,
             len(shapes), ", ".join(parts.methods), time.perf_counter() - started)
    return path, len(shapes)
