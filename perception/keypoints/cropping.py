"""Square crop windows around an object and their resampling to the network's input.

Windows are in pixel-edge coordinates of the full image: pixel (u, v) (its centre at
integer u, v as everywhere in ``perception.camera``) covers [u, u + 1] x [v, v + 1].
A window (left, top, side) resampled to size x size pixels is exactly what a camera with
``intrinsics.cropped(left, top, side, size)`` sees, so training crops can be rendered
directly while test crops are resampled from a full image; both use the same window rule.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from joinery.errors import PerceptionError

from ..camera import Camera, Intrinsics
from ..render import View

MARGIN = 1.2
"""Window side over the longer side of the object's bounding box."""


class Window(NamedTuple):
    """Square image window in full-image pixel-edge coordinates."""

    left: float
    top: float
    side: float

    def to_full(self, uv: np.ndarray, size: int) -> np.ndarray:
        """Pixel coordinates (..., 2) in a size x size resampling of the window → full image."""
        return np.array([self.left, self.top]) + (np.asarray(uv, dtype=float) + 0.5) * (self.side / size) - 0.5

    def from_full(self, uv: np.ndarray, size: int) -> np.ndarray:
        """Full-image pixel coordinates (..., 2) → a size x size resampling of the window."""
        return (np.asarray(uv, dtype=float) - np.array([self.left, self.top]) + 0.5) * (size / self.side) - 0.5

    def grid(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """Full-image columns (S,) and rows (S,) of the centres of the resampled pixels."""
        centres = np.arange(size)[:, None].repeat(2, axis=1)
        full = self.to_full(centres, size)
        return full[:, 0], full[:, 1]

    def intrinsics(self, full: Intrinsics, size: int) -> Intrinsics:
        return full.cropped(self.left, self.top, self.side, size)


def window_from_bounds(low: np.ndarray, high: np.ndarray, margin: float = MARGIN) -> Window:
    """The square window centred on the box [low, high] (pixel edges, (u, v) each), side
    ``margin`` times the box's longer side."""
    centre = (np.asarray(low, dtype=float) + np.asarray(high, dtype=float)) / 2
    side = margin * float(np.max(np.asarray(high, dtype=float) - np.asarray(low, dtype=float)))
    return Window(float(centre[0] - side / 2), float(centre[1] - side / 2), side)


def mask_bounds(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel-edge bounding box (low (u, v), high (u, v)) of the True pixels of ``mask``."""
    rows, columns = np.any(mask, axis=1), np.any(mask, axis=0)
    if not rows.any():
        raise PerceptionError("empty mask: no object pixel to crop around")
    v = np.flatnonzero(rows)
    u = np.flatnonzero(columns)
    return np.array([u[0], v[0]], dtype=float), np.array([u[-1] + 1, v[-1] + 1], dtype=float)


def crop_window(mask: np.ndarray, margin: float = MARGIN) -> Window:
    """The crop window around the object pixels of a full-image ``mask`` (H, W)."""
    return window_from_bounds(*mask_bounds(mask), margin)


def projected_window(camera: Camera, vertices: np.ndarray, margin: float = MARGIN) -> Window:
    """The window :func:`crop_window` gives for the mask of ``vertices``' mesh seen by
    ``camera`` (all in front of it), without rendering: the silhouette's bounding box is
    that of the projected vertices, clipped to the image."""
    uv, _ = camera.project(vertices)
    k = camera.intrinsics
    edges = uv + 0.5
    size = np.array([k.width, k.height], dtype=float)
    return window_from_bounds(np.clip(edges.min(axis=0), 0, size), np.clip(edges.max(axis=0), 0, size), margin)


def masked(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The colour image with every pixel off the object set to black."""
    return np.where(mask[..., None], rgb, 0).astype(np.uint8)


def crop(view: View, window: Window, size: int) -> np.ndarray:
    """The view's colour image inside ``window`` resampled (bilinear, at the crop's pixel
    centres) to size x size uint8 RGB, background (the mask, resampled too, below 0.5 and
    everything outside the image) black."""
    u, v = window.grid(size)
    rgb = _bilinear(view.rgb.astype(np.float32), u, v)
    alpha = _bilinear(view.mask.astype(np.float32)[..., None], u, v)[..., 0]
    return masked(np.clip(np.rint(rgb), 0, 255).astype(np.uint8), alpha >= 0.5)


def _bilinear(image: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``image`` (H, W, C) sampled on the grid of columns ``u`` (S,) and rows ``v`` (S,) → (S, S, C);
    zero outside the image."""
    height, width = image.shape[:2]
    padded = np.pad(image, ((1, 1), (1, 1), (0, 0)))
    u = np.clip(u + 1, 0, width + 0.999)
    v = np.clip(v + 1, 0, height + 0.999)
    u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
    du, dv = (u - u0)[None, :, None], (v - v0)[:, None, None]
    u0 = np.minimum(u0, width)
    v0 = np.minimum(v0, height)
    top = padded[v0][:, u0] * (1 - du) + padded[v0][:, u0 + 1] * du
    bottom = padded[v0 + 1][:, u0] * (1 - du) + padded[v0 + 1][:, u0 + 1] * du
    return top * (1 - dv) + bottom * dv
