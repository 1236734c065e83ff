"""Noise-free RGB-D rendering of one object on a table by ray casting (open3d).

A :class:`Scene` holds the placed object and a table top at z = 0; :func:`render`
casts one ray per pixel and returns z-depth, the object's segmentation mask,
the part under every pixel, the incidence angle and a Lambert-shaded colour image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from ._open3d import tensor
from .camera import Camera
from .mesh import Mesh
from .primitives import box

TABLE_COLOUR = np.array([0.55, 0.45, 0.35])
LIGHT = np.array([0.3, -0.4, 0.87]) / np.linalg.norm([0.3, -0.4, 0.87])


@dataclass(frozen=True)
class View:
    """One rendered image: depth (H, W) metres (0: no return), mask (H, W) of object
    pixels, part (H, W) index into the mesh's parts (-1 off the object), incidence
    (H, W) angle in radians between the ray and the surface normal, rgb (H, W, 3) uint8."""

    camera: Camera
    depth: np.ndarray
    mask: np.ndarray
    part: np.ndarray
    incidence: np.ndarray
    rgb: np.ndarray


class Scene:
    """An object mesh placed in the world by ``pose`` (4x4), optionally on a table top at z = 0."""

    def __init__(self, mesh: Mesh, pose: np.ndarray, colours: np.ndarray, table: bool = True):
        self.mesh = mesh.transformed(pose)
        self.colours = np.asarray(colours, dtype=float)
        self._raycaster = o3d.t.geometry.RaycastingScene()
        self._object_id = self._raycaster.add_triangles(self.mesh.to_open3d())
        if table:
            centre = self.mesh.vertices.mean(axis=0)
            slab = box((2.0, 2.0, 0.02), (centre[0], centre[1], -0.01))
            self._raycaster.add_triangles(slab.to_open3d())

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> dict[str, np.ndarray]:
        """Cast rays (N, 3): hit distance in units of the direction's length, geometry id,
        triangle id and the hit triangle's unit normal."""
        rays = tensor(np.concatenate([origins, directions], axis=1).astype(np.float32))
        hits = self._raycaster.cast_rays(rays)
        return {"t": hits["t_hit"].numpy(), "geometry": hits["geometry_ids"].numpy(),
                "triangle": hits["primitive_ids"].numpy(), "normal": hits["primitive_normals"].numpy()}

    def is_object(self, geometry: np.ndarray) -> np.ndarray:
        return geometry == self._object_id


def render(scene: Scene, camera: Camera, light: np.ndarray = LIGHT) -> View:
    """Render ``scene`` through ``camera`` without noise."""
    k = camera.intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width]
    local = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, dtype=float)], axis=-1).reshape(-1, 3)
    directions = local @ camera.pose[:3, :3].T
    origins = np.broadcast_to(camera.centre, directions.shape)
    hits = scene.cast(origins, directions)
    hit = np.isfinite(hits["t"])
    depth = np.where(hit, hits["t"], 0.0).astype(np.float32)
    mask = hit & scene.is_object(hits["geometry"])
    part = np.full(len(depth), -1, dtype=np.int64)
    part[mask] = scene.mesh.parts[hits["triangle"][mask]]
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    normal = hits["normal"]
    cosine = np.clip(-np.einsum("ij,ij->i", unit, normal), -1.0, 1.0)
    incidence = np.where(hit, np.arccos(np.abs(cosine)), 0.0)
    albedo = np.where(mask[:, None], scene.colours[np.maximum(part, 0)], TABLE_COLOUR)
    facing = np.where(cosine[:, None] < 0, -normal, normal)
    shade = 0.35 + 0.65 * np.clip(facing @ light, 0.0, 1.0)
    rgb = np.where(hit[:, None], albedo * shade[:, None], 0.15)
    shape = (k.height, k.width)
    return View(camera, depth.reshape(shape), mask.reshape(shape), part.reshape(shape),
                incidence.reshape(shape).astype(np.float32),
                (np.clip(rgb, 0, 1) * 255).astype(np.uint8).reshape(*shape, 3))
