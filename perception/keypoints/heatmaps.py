"""Gaussian keypoint heatmaps: the training targets and the decoding of a peak.

Heatmap coordinates are (x, y) = (column, row) of pixel centres. A target is an
unnormalised Gaussian of peak 1 at the keypoint; decoding blurs a predicted map with a
Gaussian, takes the arg-max and refines it to sub-pixel precision with one Newton step
on the log of the blurred map (exact for a Gaussian peak; Zhang et al. 2020, DARK).
"""

from __future__ import annotations

import math

import torch
from torch.nn import functional


def gaussians(keypoints: torch.Tensor, size: int, sigma: float) -> torch.Tensor:
    """Target heatmaps (B, K, size, size) for keypoints (B, K, 2) in heatmap pixels."""
    axis = torch.arange(size, dtype=keypoints.dtype, device=keypoints.device)
    dx = axis[None, None, :] - keypoints[..., 0:1]
    dy = axis[None, None, :] - keypoints[..., 1:2]
    gx = torch.exp(-dx.square() / (2 * sigma * sigma))
    gy = torch.exp(-dy.square() / (2 * sigma * sigma))
    return gy[..., :, None] * gx[..., None, :]


def blur(heatmaps: torch.Tensor, sigma: float) -> torch.Tensor:
    """Separable Gaussian blur of (B, K, H, W) maps (kernel radius 3 sigma, edges replicated)."""
    if sigma <= 0:
        return heatmaps
    radius = max(1, math.ceil(3 * sigma))
    offsets = torch.arange(-radius, radius + 1, dtype=heatmaps.dtype)
    kernel = torch.exp(-offsets.square() / (2 * sigma * sigma))
    kernel = kernel / kernel.sum()
    b, k, h, w = heatmaps.shape
    x = functional.pad(heatmaps.reshape(b * k, 1, h, w), (radius, radius, radius, radius), mode="replicate")
    x = functional.conv2d(x, kernel.view(1, 1, 1, -1))
    x = functional.conv2d(x, kernel.view(1, 1, -1, 1))
    return x.reshape(b, k, h, w)


def peaks(heatmaps: torch.Tensor, sigma: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    """Sub-pixel peaks (B, K, 2) in heatmap pixels and the raw heat at the arg-max (B, K).

    The map is blurred (``sigma`` pixels), its arg-max refined by a Newton step on the
    log of the blurred map from central differences; the step is dropped where the local
    log-map is not a peak (or the arg-max lies on the border) and clipped to one pixel.
    """
    b, k, h, w = heatmaps.shape
    smooth = blur(heatmaps, sigma)
    flat = smooth.reshape(b, k, -1).argmax(dim=-1)
    y, x = flat // w, flat % w
    heat = heatmaps.reshape(b, k, -1).gather(-1, flat[..., None])[..., 0]
    peak = smooth.reshape(b, k, -1).gather(-1, flat[..., None])[..., 0]
    logmap = torch.log(torch.clamp(smooth, min=1e-10) / torch.clamp(peak, min=1e-10)[..., None, None])
    padded = functional.pad(logmap, (1, 1, 1, 1), mode="replicate")

    def at(dx: int, dy: int) -> torch.Tensor:
        index = ((y + 1 + dy) * (w + 2) + (x + 1 + dx))[..., None]
        return padded.reshape(b, k, -1).gather(-1, index)[..., 0]

    centre = at(0, 0)
    gx, gy = (at(1, 0) - at(-1, 0)) / 2, (at(0, 1) - at(0, -1)) / 2
    hxx, hyy = at(1, 0) - 2 * centre + at(-1, 0), at(0, 1) - 2 * centre + at(0, -1)
    hxy = (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1)) / 4
    det = hxx * hyy - hxy * hxy
    peak_ok = (hxx < 0) & (det > 0) & (x > 0) & (x < w - 1) & (y > 0) & (y < h - 1)
    safe = torch.where(peak_ok, det, torch.ones_like(det))
    step_x = -(hyy * gx - hxy * gy) / safe
    step_y = -(hxx * gy - hxy * gx) / safe
    step_x = torch.where(peak_ok, step_x.clamp(-1, 1), torch.zeros_like(step_x))
    step_y = torch.where(peak_ok, step_y.clamp(-1, 1), torch.zeros_like(step_y))
    uv = torch.stack([x.to(heatmaps.dtype) + step_x, y.to(heatmaps.dtype) + step_y], dim=-1)
    return uv, heat
