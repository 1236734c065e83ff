"""A known object's pose from its segment of a depth image: ICP of the segment against its model.

The model is a point cloud with normals sampled from the object's surface in its own
frame (:class:`ModelCloud`). :func:`register` runs open3d's point-to-plane ICP with the
observed segment (world frame) as source and the model as target, from an initial
guess of the pose, so every observed point is matched to the part of the surface it
lies on (the model's back faces do not pull): first plainly within ``max_distance``,
then within four noise widths with a Tukey kernel, so that points the noise threw
past an edge do not drag the pose outwards. Its uncertainty is the ICP's
point-to-plane information, Σ JᵀJ over the matched points with J the residual's
derivative by the pose, scaled by the residual: covariance ≈ rmse² · (Σ JᵀJ)⁻¹, in the
world's axes (a pseudo-inverse: a direction no matched surface faces, such as along a
beam whose ends are hidden in the assembly, has no information and a covariance of 0
there; ``information`` tells the two apart). That covariance takes every point's error as
independent of the others', which holds across a face seen by hundreds of points but not
for the handful on a face's edge: ``information`` gives a direction that N matched points
face an error of at least ``EDGE_ERROR / N``, and none to a direction fewer than
``MIN_FACING`` face. Measured on a beam in the assembly whose end faces its neighbours hide:
its edges' points claimed a 0.4 mm sigma along its axis while its estimates there spread
over +-4 mm.

:func:`register_upright` fits the position only, for an object known to stand upright
(a peg: its turn about its axis is unobservable, and a tilt is too little to measure
from its hundred points): point-to-plane least squares over the translation, with
the same Tukey kernel.

:func:`register_planar` is the case on the table: 2D ICP of an object's top-down footprint
(its convex hull, boundary sampled every ``BOUNDARY_STEP``) onto a known outline, from
seeds of yaw, its nearest points within three median distances (at least 2 mm) matched
and aligned by SVD each round; the start of lowest mean residual wins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from joinery.errors import PerceptionError

from .evaluation import exposed_samples
from .mesh import Mesh

MIN_POINTS = 12
"""Fewer observed points than this give no estimate."""
VOXEL = 0.003
"""The observed points are thinned to one per voxel of this side (m) before the fit."""
MIN_FACING = 8.0
"""Fewest matched points (summed squared normals) facing a direction for the fit to tell it at
all (about 70 mm² of surface at ``VOXEL`` spacing)."""
EDGE_ERROR = 0.025
"""The error (m) along a direction that N points face is at least ``EDGE_ERROR / N``: points on a
face's edge pull alike, which the point-to-plane covariance, taking every point's error as its
own, does not know. Measured on D4, a beam whose end face showed 10 to 12 points was placed 2.2 to
2.9 mm off along its axis, view after view (a 0.4 mm sigma claimed); with 15 to 40 points, within
0.9 mm."""
BOUNDARY_STEP = 0.001
"""Spacing (m) of the samples along a footprint's or an outline's boundary in the planar registration."""
PLANAR_ITERATIONS = 40
"""Most rounds of the planar ICP from each start."""
ROUND = 2.0
"""A footprint or outline whose principal extents differ by less than this ratio is tried across its axis too."""


@dataclass(frozen=True)
class ModelCloud:
    """Points (N, 3) and unit outward normals (N, 3) on an object's surface, in its own frame."""

    points: np.ndarray
    normals: np.ndarray

    @staticmethod
    def of(mesh: Mesh, spacing: float, rng: np.random.Generator) -> ModelCloud:
        """Area-uniform samples of ``mesh``'s exposed surface about ``spacing`` (m) apart: the faces
        where two of its solids meet are no surface a camera sees, and an observed point near
        their edge would match them."""
        count = max(200, int(mesh.triangle_areas().sum() / spacing**2))
        return ModelCloud(*exposed_samples(mesh, count, rng, touching=True))

    @cached_property
    def cloud(self) -> o3d.geometry.PointCloud:
        """The points and normals as an open3d cloud (built once)."""
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(self.points))
        cloud.normals = o3d.utility.Vector3dVector(self.normals)
        return cloud

    @cached_property
    def centre(self) -> np.ndarray:
        """The mean of the points (3,), own frame."""
        return self.points.mean(axis=0)

    @cached_property
    def tree(self) -> cKDTree:
        """A k-d tree of the points (built once)."""
        return cKDTree(self.points)


@dataclass(frozen=True)
class PoseEstimate:
    """An object's estimated pose (4x4, own frame to world) and how well it is known.

    ``fitness``: share of the observed points within the matching distance of the model;
    ``rmse``: their residual (m); ``covariance``: 6x6 over (rx, ry, rz, tx, ty, tz) of the
    pose in the world's axes (rad, m); ``points``: the observed points used (thinned);
    ``facing``: 3x3 sum of the matched points' normals' outer products (world axes), how
    many points face each direction.
    """

    pose: np.ndarray
    fitness: float
    rmse: float
    covariance: np.ndarray
    points: int
    facing: np.ndarray

    @cached_property
    def _facing(self) -> tuple[np.ndarray, np.ndarray]:
        """How many matched points face each principal direction, and those directions (columns)."""
        return np.linalg.eigh(self.facing)

    @cached_property
    def told(self) -> np.ndarray:
        """Projection (3x3) onto the directions at least ``MIN_FACING`` matched points face."""
        counts, directions = self._facing
        faced = directions[:, counts >= MIN_FACING]
        return faced @ faced.T

    @property
    def information(self) -> np.ndarray:
        """Position information (3x3, 1/m², world axes) of the directions the fit tells, with each
        direction's error at least ``EDGE_ERROR`` over the points facing it (0 along the others)."""
        counts, directions = self._facing
        floor = directions @ np.diag((EDGE_ERROR / np.maximum(counts, MIN_FACING)) ** 2) @ directions.T
        return self.told @ np.linalg.pinv(self.covariance[3:, 3:] + floor, hermitian=True) @ self.told

    @property
    def position_sigma(self) -> float:
        """Standard deviation (m) of the point-to-plane fit along the worst-known of the directions
        it tells (without the edges' floor: how well the points pin the pose down)."""
        covariance = self.told @ self.covariance[3:, 3:] @ self.told
        return float(np.sqrt(max(np.linalg.eigvalsh(covariance).max(), 0.0)))

    @property
    def angle_sigma(self) -> float:
        """Standard deviation (rad) about the worst-known axis (0 about an axis of symmetry)."""
        return float(np.sqrt(max(np.linalg.eigvalsh(self.covariance[:3, :3]).max(), 0.0)))


def register(model: ModelCloud, observed: np.ndarray, initial: np.ndarray, max_distance: float = 0.01,
             iterations: int = 30, noise: float = 0.002) -> PoseEstimate | None:
    """The pose that lays ``model`` onto the ``observed`` points (N, 3), from ``initial``;
    None with fewer than :data:`MIN_POINTS` points or no match within ``max_distance`` (m).
    ``noise`` (m) scales the Tukey kernel that discounts points far off the surface."""
    if len(observed) < MIN_POINTS:
        return None
    source = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(observed, dtype=float)))
    source = source.voxel_down_sample(VOXEL)
    target = model.cloud
    registration = o3d.pipelines.registration
    criteria = registration.ICPConvergenceCriteria(relative_fitness=1e-7, relative_rmse=1e-7, max_iteration=iterations)
    coarse = registration.registration_icp(source, target, max_distance, np.linalg.inv(initial),
                                           registration.TransformationEstimationPointToPlane(), criteria)
    fine_distance = min(max_distance, 4 * noise)
    result = registration.registration_icp(
        source, target, fine_distance, coarse.transformation,
        registration.TransformationEstimationPointToPlane(registration.TukeyLoss(k=2 * noise)), criteria)
    matches = np.asarray(result.correspondence_set)
    if result.fitness <= 0 or len(matches) < MIN_POINTS:
        return None
    transform = np.asarray(result.transformation)
    pose = np.linalg.inv(transform)
    on_model = np.asarray(source.points)[matches[:, 0]] @ transform[:3, :3].T + transform[:3, 3]
    normals = model.normals[matches[:, 1]]
    rows = np.concatenate([np.cross(on_model, normals), normals], axis=1)  # d(residual)/d(twist), model frame
    covariance = result.inlier_rmse**2 * np.linalg.pinv(rows.T @ rows, hermitian=True)
    axes = np.kron(np.eye(2), pose[:3, :3])  # both blocks into the world's axes
    facing = pose[:3, :3] @ (normals.T @ normals) @ pose[:3, :3].T
    return PoseEstimate(pose, float(result.fitness), float(result.inlier_rmse), axes @ covariance @ axes.T,
                        len(source.points), facing)


def _tukey(residuals: np.ndarray, k: float) -> np.ndarray:
    return np.where(np.abs(residuals) < k, (1 - (residuals / k) ** 2) ** 2, 0.0)


def register_upright(model: ModelCloud, observed: np.ndarray, initial: np.ndarray, max_distance: float = 0.01,
                     iterations: int = 30, noise: float = 0.002) -> PoseEstimate | None:
    """The position that lays ``model`` onto the ``observed`` points (N, 3), its orientation
    kept as in ``initial``; None as :func:`register`. The covariance's rotation block is 0."""
    if len(observed) < MIN_POINTS:
        return None
    tree = model.tree
    rotation, position = initial[:3, :3], initial[:3, 3].copy()
    residuals, weights, normal_matrix = np.zeros(0), np.zeros(0), np.zeros((3, 3))
    for round_ in range(iterations):
        local = (observed - position) @ rotation
        distance, index = tree.query(local, distance_upper_bound=max_distance if round_ < 3 else 4 * noise)
        matched = np.isfinite(distance)
        if matched.sum() < MIN_POINTS:
            return None
        normals = model.normals[index[matched]]
        residuals = np.einsum("ij,ij->i", local[matched] - model.points[index[matched]], normals)
        weights = _tukey(residuals, 2 * noise) if round_ >= 3 else np.ones(len(residuals))
        normal_matrix = (normals * weights[:, None]).T @ normals
        shift = np.linalg.lstsq(normal_matrix, (normals * (weights * residuals)[:, None]).sum(axis=0), rcond=1e-6)[0]
        position += rotation @ shift
        if np.linalg.norm(shift) < 1e-6:
            break
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, position
    inliers = weights > 0
    rmse = float(np.sqrt(np.mean(residuals[inliers] ** 2))) if inliers.any() else 0.0
    covariance = np.zeros((6, 6))
    covariance[3:, 3:] = rotation @ (rmse**2 * np.linalg.pinv(normal_matrix)) @ rotation.T
    return PoseEstimate(pose, float(inliers.mean()), rmse, covariance, len(observed),
                        rotation @ normal_matrix @ rotation.T)


# -- the planar case: a footprint on the table laid onto an outline -------------------------------
@dataclass(frozen=True)
class PlanarFit:
    """The placement of the frame an outline is drawn in, on the table: (x, y) in m, yaw in rad
    (in [-π, π]); ``residual``: the mean distance (m) of the footprint's boundary from the outline's."""

    x: float
    y: float
    yaw: float
    residual: float


def principal_axis(xy: np.ndarray) -> tuple[float, float]:
    """Angle (rad) of the principal axis of points (N, 2) and the ratio of their extents along and across it."""
    centred = xy - xy.mean(axis=0)
    values, vectors = np.linalg.eigh(centred.T @ centred / len(xy))
    axis = vectors[:, 1]
    return math.atan2(float(axis[1]), float(axis[0])), math.sqrt(values[1] / max(values[0], 1e-12))


def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _boundary(polygon: np.ndarray, step: float = BOUNDARY_STEP) -> np.ndarray:
    """Points every ``step`` (m) along the closed polygon's edges."""
    out = []
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
        out.append(a + (b - a) * (np.arange(n) / n)[:, None])
    return np.concatenate(out)


def _icp_planar(data: np.ndarray, model: np.ndarray, tree: cKDTree, yaw: float, shift: np.ndarray,
                ) -> tuple[float, np.ndarray, float]:
    """2D ICP of the data boundary (N, 2, world) onto the model boundary (own frame) from
    own = R(yaw)ᵀ (world - shift); the own frame's yaw, position and mean residual (m)."""
    rotation = _rotation(yaw)
    for _ in range(PLANAR_ITERATIONS):
        local = (data - shift) @ rotation
        distance, nearest = tree.query(local)
        keep = distance <= max(3 * float(np.median(distance)), 0.002)
        source, target = data[keep], model[nearest[keep]]
        cs, ct = source.mean(axis=0), target.mean(axis=0)
        u, _, vt = np.linalg.svd((target - ct).T @ (source - cs))
        new = vt.T @ np.diag([1.0, np.linalg.det(vt.T @ u.T)]) @ u.T  # world = new · own + shift
        new_shift = cs - ct @ new.T
        done = np.abs(new - rotation).max() < 1e-7 and np.abs(new_shift - shift).max() < 1e-7
        rotation, shift = new, new_shift
        if done:
            break
    distance, _ = tree.query((data - shift) @ rotation)
    return math.atan2(float(rotation[1, 0]), float(rotation[0, 0])), shift, float(np.mean(distance))


def register_planar(footprint: np.ndarray, outline: np.ndarray, yaws: Sequence[float] = (), axes: bool = True
                    ) -> PlanarFit:
    """The placement of the frame ``outline`` (a closed polygon (M, 2), own frame) is drawn in that lays
    it best onto the closed polygon ``footprint`` (N, 2, world; an object's convex top-down footprint),
    from each of ``yaws`` and, with ``axes``, from their principal axes matched both ways (and across
    when either is nearly round, ``ROUND``); without, from ``yaws`` only (a prior that rules out a
    half-turned fit of a near-symmetric outline). The lowest residual wins."""
    data, model = _boundary(footprint), _boundary(outline)
    tree = cKDTree(model)
    starts = list(yaws)
    if axes:
        data_axis, data_ratio = principal_axis(data)
        model_axis, model_ratio = principal_axis(model)
        turns = (0.0, math.pi, math.pi / 2, -math.pi / 2) if min(data_ratio, model_ratio) < ROUND else (0.0, math.pi)
        starts += [data_axis - model_axis + t for t in turns]
    best: PlanarFit | None = None
    for start in starts:
        shift = data.mean(axis=0) - model.mean(axis=0) @ _rotation(start).T
        yaw, position, residual = _icp_planar(data, model, tree, start, shift)
        if best is None or residual < best.residual:
            best = PlanarFit(float(position[0]), float(position[1]), math.remainder(yaw, 2 * math.pi), residual)
    if best is None:
        raise PerceptionError("a planar registration needs a start: no yaw given and axes=False")
    return best
