"""open3d's own TSDF integration (equal weight per frame) on the same voxel-block grid, for comparison."""

from __future__ import annotations

import numpy as np
import open3d as o3d

from joinery.perception.psdf import FusionSettings

from ._open3d import CPU, tensor
from .camera import Camera


class Open3dTsdf:
    """``VoxelBlockGrid.integrate`` with the same voxels, blocks and truncation as a pSDF volume."""

    def __init__(self, settings: FusionSettings = FusionSettings()):
        self.settings = settings
        self.grid = o3d.t.geometry.VoxelBlockGrid(
            attr_names=("tsdf", "weight"), attr_dtypes=(o3d.core.float32, o3d.core.float32),
            attr_channels=(o3d.core.SizeVector([1]), o3d.core.SizeVector([1])),
            voxel_size=settings.voxel_size, block_resolution=settings.block_resolution,
            block_count=settings.block_count, device=CPU)

    def integrate(self, depth: np.ndarray, camera: Camera) -> None:
        """Fuse a segmented z-depth image (m, 0 off the object)."""
        s = self.settings
        image = o3d.t.geometry.Image(tensor(np.ascontiguousarray(depth, dtype=np.float32)))
        intrinsic = tensor(camera.intrinsics.matrix, o3d.core.float64)
        extrinsic = tensor(camera.extrinsic, o3d.core.float64)
        blocks = self.grid.compute_unique_block_coordinates(image, intrinsic, extrinsic, 1.0, s.depth_max,
                                                            s.truncation_voxels)
        self.grid.integrate(blocks, image, intrinsic, extrinsic, 1.0, s.depth_max, s.truncation_voxels)

    def extract(self, weight_threshold: float = 1.0) -> np.ndarray:
        """Marching-cubes vertices (N, 3) of voxels integrated at least ``weight_threshold`` times."""
        return self.grid.extract_triangle_mesh(weight_threshold).vertex.positions.numpy().astype(float)
