"""Ground-truth measures of a reconstruction: distances to the true mesh, chamfer, F-score.

Ground truth is the exposed surface (not buried in another solid of the union)
that at least one of the views saw: a surface never in view (an object's
underside on the table) cannot be reconstructed and is not counted against it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .camera import Camera
from .mesh import Mesh, points_tensor
from .noise import MAX_INCIDENCE
from .render import Scene


def surface_distance(points: np.ndarray, mesh: Mesh) -> np.ndarray:
    """Unsigned distance (m) from each point (N, 3) to the mesh surface."""
    return mesh.raycasting_scene().compute_distance(points_tensor(points)).numpy().astype(float)


BURIED_PROBE = 1e-4
"""How far (m) out along its normal ``exposed_samples(touching=True)`` probes a surface point."""


def exposed_samples(mesh: Mesh, count: int, rng: np.random.Generator,
                    touching: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Area-uniform samples (points, normals) of the surface not inside another solid; with
    ``touching``, nor laid against one (a beam's boxes end to end): a point is buried when
    ``BURIED_PROBE`` out along its normal it lies inside another solid."""
    points, normals, triangles = mesh.sample_surface(count, rng)
    probes, depth = (points + BURIED_PROBE * normals, 0.0) if touching else (points, -1e-5)
    solid_of = mesh.solids[triangles]
    buried = np.zeros(len(points), dtype=bool)
    for solid in np.unique(mesh.solids):
        raycaster = Mesh.solid(mesh.vertices, mesh.triangles[mesh.solids == solid]).raycasting_scene()
        others = solid_of != solid
        inside = raycaster.compute_signed_distance(points_tensor(probes[others])).numpy() < depth
        buried[np.flatnonzero(others)[inside]] = True
    return points[~buried], normals[~buried]


def seen_by(points: np.ndarray, normals: np.ndarray, scene: Scene, cameras: Sequence[Camera],
            tolerance: float = 0.001) -> np.ndarray:
    """Which surface points some camera sees unoccluded within the sensor's incidence limit."""
    seen = np.zeros(len(points), dtype=bool)
    for camera in cameras:
        offset = points - camera.centre
        distance = np.linalg.norm(offset, axis=1)
        direction = offset / distance[:, None]
        facing = -np.einsum("ij,ij->i", direction, normals) >= np.cos(MAX_INCIDENCE)
        hits = scene.cast(np.broadcast_to(camera.centre, points.shape).copy(), direction)
        seen |= facing & (np.abs(hits["t"] - distance) <= tolerance)
    return seen


@dataclass(frozen=True)
class ReconstructionScore:
    """Chamfer distance (mm), precision, recall and F-score at ``threshold_mm``."""

    chamfer_mm: float
    precision: float
    recall: float
    fscore: float
    threshold_mm: float


def score_reconstruction(points: np.ndarray, mesh: Mesh, truth: np.ndarray,
                         threshold: float = 0.002) -> ReconstructionScore:
    """Compare reconstructed points with the mesh (precision) and truth samples with the points (recall)."""
    to_surface = surface_distance(points, mesh)
    to_points, _ = cKDTree(points).query(truth)
    precision = float(np.mean(to_surface <= threshold))
    recall = float(np.mean(to_points <= threshold))
    fscore = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    chamfer = 0.5 * (to_surface.mean() + to_points.mean())
    return ReconstructionScore(1000 * float(chamfer), precision, recall, fscore, 1000 * threshold)
