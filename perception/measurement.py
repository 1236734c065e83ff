"""From a segmented RGB-D view to fusion input: depth and per-pixel σ from measured data alone.

The incidence angle of Eq. 11 comes from normals of the measured depth image
(smoothed within the mask). Each pixel's depth is then replaced by the
inverse-variance weighted mean of its neighbours on the same surface (within
``window_px`` pixels and ``edge_sigmas`` standard deviations in depth), with the
variance of that mean, 1 / Σ wᵢ: the sensor's noise is independent per pixel, so a
voxel seen by many pixels is measured better than by one. Work is confined to the
mask's bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from joinery.errors import PerceptionError

from .camera import Camera, Intrinsics
from .noise import sigma_mm
from .render import View


@dataclass(frozen=True)
class MeasurementSettings:
    """Mask erosion (px), normal smoothing (px), averaging window radius (px, 0 for none), depth gate (σ)."""

    erode_px: int = 2
    smoothing_px: float = 2.0
    window_px: int = 2
    edge_sigmas: float = 3.0


@dataclass(frozen=True)
class Measurement:
    """Depth (H, W) m, 0 where not the segmented object, and its σ (H, W) m."""

    camera: Camera
    depth: np.ndarray
    sigma: np.ndarray


def _window(mask: np.ndarray, margin: int) -> tuple[slice, slice]:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return (slice(max(rows[0] - margin, 0), min(rows[-1] + margin + 1, mask.shape[0])),
            slice(max(cols[0] - margin, 0), min(cols[-1] + margin + 1, mask.shape[1])))


def _incidence(depth: np.ndarray, valid: np.ndarray, intrinsics: Intrinsics, origin: tuple[int, int],
               smoothing_px: float) -> np.ndarray:
    weight = ndimage.gaussian_filter(valid.astype(float), smoothing_px)
    smooth = ndimage.gaussian_filter(np.where(valid, depth, 0.0), smoothing_px) / np.maximum(weight, 1e-9)
    k = intrinsics
    v, u = np.mgrid[0:depth.shape[0], 0:depth.shape[1]]
    rays = np.stack([(u + origin[1] - k.cx) / k.fx, (v + origin[0] - k.cy) / k.fy, np.ones_like(smooth)], axis=-1)
    points = rays * smooth[..., None]
    step = max(1, round(smoothing_px))
    du = np.roll(points, -step, axis=1) - np.roll(points, step, axis=1)
    dv = np.roll(points, -step, axis=0) - np.roll(points, step, axis=0)
    normal = np.cross(du, dv)
    cosine = np.abs(np.einsum("hwc,hwc->hw", normal, rays)) / np.maximum(
        np.linalg.norm(normal, axis=-1) * np.linalg.norm(rays, axis=-1), 1e-12)
    return np.arccos(np.clip(cosine, 0.0, 1.0))


def _average(depth: np.ndarray, sigma: np.ndarray, valid: np.ndarray, radius: int,
             edge_sigmas: float) -> tuple[np.ndarray, np.ndarray]:
    pad = ((radius, radius), (radius, radius))
    d, s, ok = np.pad(depth, pad), np.pad(sigma, pad, constant_values=1.0), np.pad(valid, pad)
    height, width = depth.shape
    weight_sum = np.zeros_like(depth)
    weighted = np.zeros_like(depth)
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            nd, ns, nok = (a[dy:dy + height, dx:dx + width] for a in (d, s, ok))
            same = nok & (np.abs(nd - depth) <= edge_sigmas * np.hypot(ns, sigma))
            w = np.where(same, 1.0 / np.square(np.maximum(ns, 1e-9)), 0.0)
            weight_sum += w
            weighted += w * nd
    mean = weighted / np.maximum(weight_sum, 1e-30)
    return np.where(valid, mean, 0.0), np.where(valid, 1.0 / np.sqrt(np.maximum(weight_sum, 1e-30)), 0.0)


def measure(view: View, settings: MeasurementSettings = MeasurementSettings()) -> Measurement:
    """The view's object pixels as depth with σ under the D415 model (Eq. 9–11)."""
    valid = view.mask & (view.depth > 0)
    if not valid.any():
        where = np.round(view.camera.centre, 3).tolist()
        raise PerceptionError(f"view from the camera at {where}: the segmentation mask is empty "
                              "(the view misses the object)")
    margin = int(np.ceil(3 * settings.smoothing_px)) + settings.window_px + 2
    rows, cols = _window(valid, margin)
    depth, inside = view.depth[rows, cols].astype(float), valid[rows, cols]
    if settings.erode_px > 0:
        inside = ndimage.binary_erosion(inside, iterations=settings.erode_px)
    incidence = _incidence(depth, inside, view.camera.intrinsics, (rows.start, cols.start), settings.smoothing_px)
    sigma = np.where(inside, sigma_mm(depth * 1000.0, incidence, view.camera.intrinsics.fx) / 1000.0, 0.0)
    if settings.window_px > 0:
        depth, sigma = _average(depth, sigma, inside, settings.window_px, settings.edge_sigmas)
    full_depth, full_sigma = np.zeros(view.depth.shape, np.float32), np.zeros(view.depth.shape, np.float32)
    full_depth[rows, cols] = np.where(inside, depth, 0.0)
    full_sigma[rows, cols] = sigma
    return Measurement(view.camera, full_depth, full_sigma)
