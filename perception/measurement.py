"""From a segmented RGB-D view to fusion input: depth and per-pixel σ from measured data alone.

The mask is eroded (silhouette pixels are unreliable). The incidence angle θ of
Eq. 11 comes from normals of the measured depth image smoothed within the mask.
Each pixel's depth is then replaced by the mean of its neighbours on the
same surface (within ``window_px`` pixels, smoothed depths within ``edge_sigmas``
standard deviations) with the σ of that mean: the sensor's noise is independent
per pixel, so a voxel seen by many pixels is measured better than by one. Work is
confined to the mask's bounding box.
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


def _smooth(depth: np.ndarray, valid: np.ndarray, smoothing_px: float) -> np.ndarray:
    """Depth smoothed within the mask (normalised convolution)."""
    weight = ndimage.gaussian_filter(valid.astype(float), smoothing_px)
    return ndimage.gaussian_filter(np.where(valid, depth, 0.0), smoothing_px) / np.maximum(weight, 1e-9)


def _incidence(smooth: np.ndarray, intrinsics: Intrinsics, origin: tuple[int, int], smoothing_px: float) -> np.ndarray:
    """Angle between each pixel's ray and the smoothed surface's normal."""
    k = intrinsics
    v, u = np.mgrid[0:smooth.shape[0], 0:smooth.shape[1]]
    rays = np.stack([(u + origin[1] - k.cx) / k.fx, (v + origin[0] - k.cy) / k.fy, np.ones_like(smooth)], axis=-1)
    points = rays * smooth[..., None]
    step = max(1, round(smoothing_px))
    du = np.roll(points, -step, axis=1) - np.roll(points, step, axis=1)
    dv = np.roll(points, -step, axis=0) - np.roll(points, step, axis=0)
    normal = np.cross(du, dv)
    cosine = np.abs(np.einsum("hwc,hwc->hw", normal, rays)) / np.maximum(
        np.linalg.norm(normal, axis=-1) * np.linalg.norm(rays, axis=-1), 1e-12)
    return np.arccos(np.clip(cosine, 0.0, 1.0))


def _average(depth: np.ndarray, smooth: np.ndarray, sigma: np.ndarray, valid: np.ndarray, radius: int,
             edge_sigmas: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean of the neighbours on the same surface (smoothed depths within ``edge_sigmas``
    σ of each other) and its σ, √(Σ σᵢ²) / n. Equal weights and a gate on smoothed depth
    keep the mean unbiased: neither depends on the centre pixel's own noise."""
    pad = ((radius, radius), (radius, radius))
    d, m, s, ok = np.pad(depth, pad), np.pad(smooth, pad), np.pad(sigma, pad), np.pad(valid, pad)
    height, width = depth.shape
    count, total, variance = np.zeros_like(depth), np.zeros_like(depth), np.zeros_like(depth)
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            nd, nm, ns, nok = (a[dy:dy + height, dx:dx + width] for a in (d, m, s, ok))
            same = nok & (np.abs(nm - smooth) <= edge_sigmas * np.hypot(ns, sigma))
            count += same
            total += np.where(same, nd, 0.0)
            variance += np.where(same, np.square(ns), 0.0)
    count = np.maximum(count, 1)
    return np.where(valid, total / count, 0.0), np.where(valid, np.sqrt(variance) / count, 0.0)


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
    smooth = _smooth(depth, inside, settings.smoothing_px)
    incidence = _incidence(smooth, view.camera.intrinsics, (rows.start, cols.start), settings.smoothing_px)
    sigma = np.where(inside, sigma_mm(depth * 1000.0, incidence, view.camera.intrinsics.fx) / 1000.0, 0.0)
    if settings.window_px > 0:
        depth, sigma = _average(depth, smooth, sigma, inside, settings.window_px, settings.edge_sigmas)
    full_depth, full_sigma = np.zeros(view.depth.shape, np.float32), np.zeros(view.depth.shape, np.float32)
    full_depth[rows, cols] = np.where(inside, depth, 0.0)
    full_sigma[rows, cols] = sigma
    return Measurement(view.camera, full_depth, full_sigma)
