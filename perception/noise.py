"""The RealSense D415 depth-noise model of the thesis (Eq. 9–11).

The measurement standard deviation of a pixel is the root sum of squares of the
RMS error of a plane at depth d (Eq. 9, with the focal length of Eq. 10) and the
incidence-angle error (Eq. 11)::

    E_drms = 0.08 d² / (55 f)        (mm, d in mm, f in pixels)
    E_θ    = θ / (π/2 − θ)²          (mm, θ the angle between ray and surface normal)
    σ²     = E_drms² + E_θ²

:func:`add_noise` draws noisy depth with the true incidence angle (the simulator's
job); ``perception.measurement`` evaluates the same model from measured depth alone.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .render import View

MAX_INCIDENCE = np.radians(80.0)
"""Beyond this incidence angle the sensor returns no depth."""


def sigma_mm(depth_mm: np.ndarray, incidence: np.ndarray, focal_px: float) -> np.ndarray:
    """Standard deviation in mm of a depth measurement (Eq. 9 and 11 combined)."""
    rms = 0.08 * np.square(depth_mm) / (55.0 * focal_px)
    theta = np.clip(incidence, 0.0, MAX_INCIDENCE)
    angular = theta / np.square(np.pi / 2 - theta)
    return np.sqrt(np.square(rms) + np.square(angular))


def add_noise(view: View, rng: np.random.Generator) -> View:
    """The view with D415 depth noise drawn from the true incidence; no return beyond ``MAX_INCIDENCE``."""
    valid = view.depth > 0
    sigma = sigma_mm(view.depth * 1000.0, view.incidence, view.camera.intrinsics.fx) / 1000.0
    noisy = view.depth + rng.standard_normal(view.depth.shape) * sigma
    keep = valid & (view.incidence <= MAX_INCIDENCE) & (noisy > 0)
    return replace(view, depth=np.where(keep, noisy, 0.0).astype(np.float32))
