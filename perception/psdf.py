"""Probabilistic signed distance fusion (pSDF, thesis Eq. 1) on open3d's hashed voxel blocks.

Every voxel holds its signed distance as a Gaussian. The grid is an
``open3d.t.geometry.VoxelBlockGrid`` (unbounded: blocks are allocated where a view
sees surface) with two float attributes: ``tsdf``, the mean signed distance over the
truncation distance (open3d's convention, so its marching cubes extracts our
surface), and ``weight``, the inverse variance Σ 1/σ² in 1/mm², so that the fused
variance is 1/weight. Eq. 1 in inverse-variance form is exactly :func:`fuse`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from joinery.errors import PerceptionError

from ._open3d import CPU, tensor
from .camera import Camera

log = logging.getLogger(__name__)

_FLOAT = o3d.core.float32


@dataclass(frozen=True)
class FusionSettings:
    """Voxel edge (m), truncation in front of the measured surface and behind it (voxels),
    voxels per block edge, block capacity, farthest depth used (m) and the largest
    fused σ (m) kept on extraction. A short truncation behind the surface keeps one
    side of a thin wall from overwriting the other."""

    voxel_size: float = 0.002
    truncation_voxels: float = 4.0
    behind_voxels: float = 2.0
    block_resolution: int = 8
    block_count: int = 50_000
    depth_max: float = 3.0
    max_sigma: float = 0.004

    @property
    def truncation(self) -> float:
        return self.voxel_size * self.truncation_voxels


@dataclass(frozen=True)
class SurfaceCloud:
    """Extracted surface: points (N, 3) m, unit normals (N, 3), σ (N,) m per point."""

    points: np.ndarray
    normals: np.ndarray
    sigma: np.ndarray

    def __len__(self) -> int:
        return len(self.points)


def fuse(mean: np.ndarray, weight: np.ndarray, measurement: np.ndarray,
         measurement_weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian update of Eq. 1 with weights w = 1/σ²: returns the fused mean and weight.

    d_k = (d_{k-1} σ²_sens + d_sens σ²_{k-1}) / (σ²_{k-1} + σ²_sens) = (d w + d_s w_s) / (w + w_s)
    and σ²_k = σ²_{k-1} σ²_sens / (σ²_{k-1} + σ²_sens) = 1 / (w + w_s); an unseen voxel has w = 0.
    """
    total = weight + measurement_weight
    return (mean * weight + measurement * measurement_weight) / total, total


def _tensor_image(array: np.ndarray) -> o3d.t.geometry.Image:
    return o3d.t.geometry.Image(tensor(np.ascontiguousarray(array, dtype=np.float32)))


class PsdfVolume:
    """A pSDF voxel-block grid fused one segmented depth view at a time."""

    def __init__(self, settings: FusionSettings = FusionSettings()):
        self.settings = settings
        self.grid = o3d.t.geometry.VoxelBlockGrid(
            attr_names=("tsdf", "weight"), attr_dtypes=(_FLOAT, _FLOAT),
            attr_channels=(o3d.core.SizeVector([1]), o3d.core.SizeVector([1])),
            voxel_size=settings.voxel_size, block_resolution=settings.block_resolution,
            block_count=settings.block_count, device=CPU)
        res = settings.block_resolution
        z, y, x = np.meshgrid(*(np.arange(res, dtype=np.float32),) * 3, indexing="ij")
        self._voxel_offsets = np.stack([x, y, z], axis=-1).reshape(-1, 3) * np.float32(settings.voxel_size)
        """Offsets (res³, 3) of a block's voxels in the order of the attribute arrays (x fastest)."""
        self.views = 0

    def integrate(self, depth: np.ndarray, sigma: np.ndarray, camera: Camera) -> None:
        """Fuse one view: z-depth (H, W) in m, 0 for pixels that are not the segmented object,
        and the per-pixel measurement σ (H, W) in m."""
        if not np.any(depth > 0):
            raise PerceptionError(f"view {self.views + 1}: the segmented depth is empty (no object pixels)")
        s = self.settings
        start = time.perf_counter()
        intrinsic = tensor(camera.intrinsics.matrix, o3d.core.float64)
        extrinsic = tensor(camera.extrinsic, o3d.core.float64)
        blocks = self.grid.compute_unique_block_coordinates(_tensor_image(depth), intrinsic, extrinsic, 1.0,
                                                            s.depth_max, s.truncation_voxels)
        hashmap = self.grid.hashmap()
        hashmap.activate(blocks)
        buffers, _ = hashmap.find(blocks)
        res = s.block_resolution
        rotation = camera.extrinsic[:3, :3].astype(np.float32)
        translation = camera.extrinsic[:3, 3].astype(np.float32)
        origins = (blocks.numpy().astype(np.float32) * (res * s.voxel_size)) @ rotation.T + translation
        local = (origins[:, None, :] + (self._voxel_offsets @ rotation.T)[None, :, :]).reshape(-1, 3)
        indices = (buffers.numpy().astype(np.int64)[:, None] * res ** 3 + np.arange(res ** 3)).reshape(-1)
        k = camera.intrinsics
        z = local[:, 2]
        safe_z = np.where(z > 1e-6, z, np.float32(np.inf))
        u = local[:, 0] / safe_z * np.float32(k.fx) + np.float32(k.cx + 0.5)
        v = local[:, 1] / safe_z * np.float32(k.fy) + np.float32(k.cy + 0.5)
        inside = (u >= 0) & (u < k.width) & (v >= 0) & (v < k.height) & (z > 1e-6)
        pixel = v[inside].astype(np.int64) * k.width + u[inside].astype(np.int64)
        z, indices = z[inside], indices[inside]
        measured = depth.reshape(-1)[pixel]
        sdf = measured - z
        seen = (measured > 0) & (sdf >= -s.voxel_size * s.behind_voxels)
        indices = indices[seen]
        measurement = np.minimum(sdf[seen], s.truncation) / s.truncation
        measurement_weight = 1.0 / np.square(sigma.reshape(-1)[pixel[seen]] * 1000.0)
        tsdf = self.grid.attribute("tsdf").numpy().reshape(-1)
        weight = self.grid.attribute("weight").numpy().reshape(-1)
        tsdf[indices], weight[indices] = fuse(tsdf[indices], weight[indices], measurement, measurement_weight)
        self.views += 1
        log.debug("view %d: %d blocks, %d voxels updated in %.1f ms", self.views, len(blocks), len(indices),
                  1000 * (time.perf_counter() - start))

    def extract(self) -> SurfaceCloud:
        """Marching-cubes vertices of the fused zero level (one per crossed voxel edge: a
        uniform sample) with normals and per-point σ, dropping surface whose fused σ
        exceeds ``max_sigma`` and the rare vertex without a normal; points sorted by x, y, z."""
        s = self.settings
        threshold = 1.0 / (s.max_sigma * 1000.0) ** 2
        nothing = PerceptionError(f"no surface with σ <= {s.max_sigma * 1000:g} mm in the fused volume "
                                  f"after {self.views} view(s)")
        if self.grid.hashmap().size() == 0:
            raise nothing
        try:
            mesh = self.grid.extract_triangle_mesh(threshold)
        except RuntimeError as error:  # open3d's complaint about finding no vertex
            raise nothing from error
        if mesh.vertex.positions.shape[0] == 0:
            raise nothing
        points = mesh.vertex.positions.numpy().astype(float)
        normals = mesh.vertex.normals.numpy().astype(float)
        length = np.linalg.norm(normals, axis=1)
        points, normals = points[length > 1e-9], normals[length > 1e-9] / length[length > 1e-9, None]
        order = np.lexsort(points.T[::-1])  # open3d extracts in parallel: fix the order
        points, normals = points[order], normals[order]
        return SurfaceCloud(points, normals, np.sqrt(self.variance_at(points)))

    def variance_at(self, points: np.ndarray) -> np.ndarray:
        """Fused variance (m²) at world points by trilinear interpolation over observed voxels."""
        s = self.settings
        res = s.block_resolution
        grid_position = points / s.voxel_size
        base = np.floor(grid_position).astype(np.int64)
        fraction = grid_position - base
        weight = self.grid.attribute("weight").numpy().reshape(-1)
        total = np.zeros(len(points))
        inverse = np.zeros(len(points))
        for offset in np.ndindex(2, 2, 2):
            corner = base + np.array(offset)
            block = np.floor_divide(corner, res)
            local = corner - block * res
            buffers, found = self.grid.hashmap().find(tensor(block.astype(np.int32)))
            buffers, found = buffers.numpy().astype(np.int64), found.numpy()
            flat = buffers * res ** 3 + local[:, 2] * res * res + local[:, 1] * res + local[:, 0]
            w = np.where(found, weight[np.where(found, flat, 0)], 0.0)
            share = np.prod(np.where(np.array(offset) == 1, fraction, 1 - fraction), axis=1) * (w > 0)
            inverse += share / np.maximum(w, 1e-12)
            total += share
        variance_mm2 = inverse / np.maximum(total, 1e-12)
        return np.where(total > 0, variance_mm2, np.inf) * 1e-6
