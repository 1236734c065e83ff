"""Table-top segmentation: the table plane by RANSAC, one segment per object by DBSCAN (open3d).

Input is a point cloud of a table-top scene in the world frame (N x 3, metres), e.g.
back-projected measured depth of several views or a fused pSDF surface, optionally with
normals and a per-point σ (m). :func:`segment_table_top` runs, top to bottom:

1. **Plane.** open3d's RANSAC (``segment_plane``, seeded) on an evenly strided subsample of
   at most ``plane_sample`` points, refined by least squares over every point within
   ``plane_distance`` of it and oriented along ``up``. No plane (too few inliers, or a
   plane tilted more than ``max_tilt_deg`` from ``up``) is a :class:`PerceptionError`.
2. **Above the table.** A point is kept when its height h above the plane exceeds
   ``min_height`` and, where σ is given, ``height_sigmas`` · σ: the plane's inliers, what
   lies below the table and the table's noise go.
3. **Clusters.** The kept points are averaged into ``voxel`` cubes and open3d's DBSCAN
   (``cluster_dbscan``, ``eps``, ``min_points``) clusters the voxel centres; every point
   takes its voxel's cluster. DBSCAN's noise and clusters of fewer than ``min_voxels``
   voxels or with a longest side under ``min_extent`` (too small to be a tool) are dropped.

Thresholds, from the D415 model (``noise.py``) at the working distance of about 0.45 m:
one pixel has σ = 0.29 mm on a plane seen head-on (Eq. 9), 0.6 mm at 30° and 1.8 mm at
50° incidence (Eq. 11; the table seen from a camera 30° off vertical, at the image centre
and at its edge); averaged over its 5 × 5 same-surface neighbours (``measurement.measure``)
that is about 0.06 to 0.4 mm. ``plane_distance`` = 2 mm holds the table out to 5σ of the
worst averaged pixel. ``min_height`` = 2.5 mm is above 6σ of the table's averaged pixels
and still 1.5 mm (more than 2σ of even a raw pixel at 30°) below the top of a 4 mm-thin
spoon handle, so the handle's top surface survives and the table's noise does not. The σ
term is for raw or poorly seen points: a point with σ = 2 mm must stand 6 mm up.
``voxel`` = 2 mm is the pSDF's voxel; ``eps`` = 5 mm (2.5 voxels) bridges a missing voxel
but not a wider gap; ``min_voxels`` = 100 (400 mm² of surface at 2 mm) and ``min_extent``
= 2 cm drop specks at silhouettes, while the smallest tool (a spoon's top, 18 x 3 cm) has
several hundred voxels.

Tools closer than about ``eps`` (5 mm, up to 7 mm with the voxels' quantisation) merge
into one segment: DBSCAN has no notion of objects, only of gaps. Two spoons side by side
3 mm apart give one segment; 20 mm apart, two (both tested).

Measured (tests/perception/test_segmentation.py; held-out instances 1000, three noisy
1280 × 720 D415 views at 0.45 m and 60° elevation, measured depth back-projected, 2.5 M
points, 0.6 s on two cores): hammer and cup, exactly two segments, point precision
0.99996 / 0.9947 and recall 0.939 / 0.965 against the renderer's labels (which the
segmentation never sees); a lone spoon, precision 0.9998 and recall 0.870; two spoons
20 mm apart, precision 0.9998 / 0.9990, recall 0.865 / 0.867. What recall misses is each
object's foot (surface within 2.5 mm of the table); what precision misses is table pixels
mixed into a silhouette (the cup's).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from joinery.errors import PerceptionError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SegmentationSettings:
    """RANSAC: inlier distance (m), iterations, sample size cap, seed; the table's expected
    normal ``up`` and the largest tilt from it (degrees); the least share of points on the
    plane. Above the table: least height (m) and σ multiple. DBSCAN: voxel (m), eps (m),
    min_points. A tool: at least ``min_voxels`` voxels and a longest side of ``min_extent`` (m)."""

    plane_distance: float = 0.002
    ransac_iterations: int = 1000
    plane_sample: int = 200_000
    seed: int = 0
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    max_tilt_deg: float = 25.0
    min_plane_fraction: float = 0.05
    min_height: float = 0.0025
    height_sigmas: float = 3.0
    voxel: float = 0.002
    eps: float = 0.005
    min_points: int = 4
    min_voxels: int = 100
    min_extent: float = 0.02


@dataclass(frozen=True)
class TablePlane:
    """The table: unit normal (3,) pointing up and offset d (m), so that the height of a
    world point p above the table is ``normal · p + offset``; ``inliers`` counts the points
    within the RANSAC distance."""

    normal: np.ndarray
    offset: float
    inliers: int

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed height (N,) of world points (N, 3) above the table, metres."""
        return np.asarray(points, dtype=float) @ self.normal + self.offset


@dataclass(frozen=True, eq=False)
class Segment:
    """One object on the table: indices (M,) into the input cloud, its points (M, 3) in the
    world (m), their normals and σ where the input had them; centroid (3,); axis-aligned
    extent (3,) in the world axes; oriented box (open3d's PCA box: centre, rotation whose
    columns are its axes, extent along them); its height above the table (99th percentile of its points' heights,
    so that a few stray pixels mixed across a silhouette do not count)."""

    indices: np.ndarray
    points: np.ndarray
    normals: np.ndarray | None
    sigma: np.ndarray | None
    centroid: np.ndarray
    aabb_extent: np.ndarray
    obb_centre: np.ndarray
    obb_rotation: np.ndarray
    obb_extent: np.ndarray
    height: float

    def __len__(self) -> int:
        return len(self.indices)


@dataclass(frozen=True)
class Segmentation:
    """The table plane and the segments, sorted by centroid (x, then y)."""

    plane: TablePlane
    segments: tuple[Segment, ...]


def _check(points: np.ndarray, normals: np.ndarray | None, sigma: np.ndarray | None) -> np.ndarray:
    cloud = np.asarray(points, dtype=float)
    if cloud.ndim != 2 or cloud.shape[1] != 3:
        raise PerceptionError(f"a point cloud is N x 3, got shape {cloud.shape}")
    if len(cloud) < 3:
        raise PerceptionError(f"the point cloud has {len(cloud)} points: no table plane can be fitted")
    if not np.all(np.isfinite(cloud)):
        raise PerceptionError(f"the point cloud has {int((~np.isfinite(cloud)).any(axis=1).sum())} "
                              "non-finite points")
    if normals is not None and np.shape(normals) != cloud.shape:
        raise PerceptionError(f"normals of shape {np.shape(normals)} for {len(cloud)} points")
    if sigma is not None and np.shape(sigma) != (len(cloud),):
        raise PerceptionError(f"sigma of shape {np.shape(sigma)} for {len(cloud)} points")
    return cloud


def fit_table(points: np.ndarray, settings: SegmentationSettings = SegmentationSettings()) -> TablePlane:
    """The table plane of a world-frame cloud (N, 3): seeded RANSAC, least-squares refit, normal along ``up``."""
    cloud = _check(points, None, None)
    stride = max(1, -(-len(cloud) // settings.plane_sample))
    sample = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud[::stride]))
    o3d.utility.random.seed(settings.seed)
    model, _ = sample.segment_plane(settings.plane_distance, 3, settings.ransac_iterations)
    normal = np.asarray(model[:3], dtype=float)
    offset = float(model[3]) / float(np.linalg.norm(normal))
    normal /= np.linalg.norm(normal)
    near = np.abs(cloud @ normal + offset) <= settings.plane_distance
    if near.sum() >= 3:
        centre = cloud[near].mean(axis=0)
        normal = np.linalg.svd(cloud[near] - centre, full_matrices=False)[2][2]
        offset = -float(normal @ centre)
        near = np.abs(cloud @ normal + offset) <= settings.plane_distance
    up = np.asarray(settings.up, dtype=float) / np.linalg.norm(settings.up)
    if normal @ up < 0:
        normal, offset = -normal, -offset
    tilt = float(np.degrees(np.arccos(np.clip(normal @ up, -1.0, 1.0))))
    count = int(near.sum())
    if count < settings.min_plane_fraction * len(cloud) or count < 3:
        raise PerceptionError(f"no table plane: the best plane holds {count} of {len(cloud)} points "
                              f"(at least {settings.min_plane_fraction:.0%} needed)")
    if tilt > settings.max_tilt_deg:
        raise PerceptionError(f"no table plane: the best plane (normal {np.round(normal, 3).tolist()}) is "
                              f"tilted {tilt:.1f}° from up, more than {settings.max_tilt_deg}°")
    return TablePlane(normal, offset, count)


def _voxels(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Voxel of every point (its index into the centres) and the voxel centres (mean of their points)."""
    keys = np.floor(points / size).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse)
    centres = np.stack([np.bincount(inverse, points[:, i]) for i in range(3)], axis=1) / counts[:, None]
    return inverse, centres


def segment_of(cloud: np.ndarray, indices: np.ndarray, plane: TablePlane, normals: np.ndarray | None = None,
               sigma: np.ndarray | None = None) -> Segment:
    """The segment of the points ``indices`` of ``cloud`` (N, 3) standing on ``plane`` (their
    normals and σ taken from the whole cloud's, where given)."""
    points = cloud[indices]
    box = o3d.geometry.OrientedBoundingBox.create_from_points(o3d.utility.Vector3dVector(points))
    return Segment(indices, points, None if normals is None else np.asarray(normals)[indices],
                   None if sigma is None else np.asarray(sigma)[indices], points.mean(axis=0),
                   points.max(axis=0) - points.min(axis=0), np.asarray(box.center).copy(),
                   np.asarray(box.R).copy(), np.asarray(box.extent).copy(),
                   float(np.percentile(plane.height(points), 99.0)))


def segment_table_top(points: np.ndarray, normals: np.ndarray | None = None, sigma: np.ndarray | None = None,
                      settings: SegmentationSettings = SegmentationSettings()) -> Segmentation:
    """The table plane and one segment per object above it (module docstring: the steps and
    thresholds). ``points`` (N, 3) world metres; ``normals`` (N, 3) and ``sigma`` (N,) metres
    are optional and carried into the segments. Deterministic for the settings' seed."""
    start = time.perf_counter()
    cloud = _check(points, normals, sigma)
    plane = fit_table(cloud, settings)
    height = plane.height(cloud)
    floor = np.full(len(cloud), settings.min_height)
    if sigma is not None:
        floor = np.maximum(floor, settings.height_sigmas * np.asarray(sigma, dtype=float))
    above = np.flatnonzero(height > floor)
    segments: list[Segment] = []
    dropped = 0
    if len(above):
        voxel_of, centres = _voxels(cloud[above], settings.voxel)
        labels = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(centres)).cluster_dbscan(
            settings.eps, settings.min_points))
        for label in range(int(labels.max()) + 1):
            members = labels == label
            extent = centres[members].max(axis=0) - centres[members].min(axis=0)
            if members.sum() < settings.min_voxels or extent.max() < settings.min_extent:
                dropped += 1
                continue
            segments.append(segment_of(cloud, above[members[voxel_of]], plane, normals, sigma))
    segments.sort(key=lambda s: (float(s.centroid[0]), float(s.centroid[1])))
    log.info("segmentation: %d points, table %d inliers (normal %s), %d above it, %d segments "
             "(%d clusters too small), %.2f s", len(cloud), plane.inliers, np.round(plane.normal, 3).tolist(),
             len(above), len(segments), dropped, time.perf_counter() - start)
    return Segmentation(plane, tuple(segments))


@dataclass(frozen=True)
class ObjectMatch:
    """One ground-truth object and the segment assigned to it (index into the segments, None
    when none overlaps it): shared points, precision (shared / segment points) and recall
    (shared / the object's points)."""

    object: int
    segment: int | None
    shared: int
    precision: float
    recall: float


def match_segments(segments: Sequence[Segment], truth: Sequence[np.ndarray]) -> tuple[ObjectMatch, ...]:
    """Assign segments to ground-truth objects one to one by point overlap (largest first) and
    measure per-object point precision and recall. ``truth[k]`` holds the input-cloud indices of
    object k's points."""
    overlap = np.array([[len(np.intersect1d(segment.indices, np.asarray(object_indices)))
                         for segment in segments] for object_indices in truth], dtype=np.int64)
    overlap = overlap.reshape(len(truth), len(segments))
    assigned: dict[int, int] = {}
    taken: set[int] = set()
    for flat in np.argsort(-overlap, axis=None, kind="stable"):
        k, column = divmod(int(flat), len(segments))
        if overlap[k, column] == 0:
            break
        if k not in assigned and column not in taken:
            assigned[k] = column
            taken.add(column)
    matches = []
    for k, object_indices in enumerate(truth):
        s = assigned.get(k)
        shared = 0 if s is None else int(overlap[k, s])
        precision = 0.0 if s is None else shared / max(len(segments[s]), 1)
        matches.append(ObjectMatch(k, s, shared, precision, shared / max(len(object_indices), 1)))
    return tuple(matches)
