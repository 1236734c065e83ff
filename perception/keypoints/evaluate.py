"""Held-out accuracy of a keypoint model on full D415 images.

Each held-out instance (index >= ``HELD_OUT_START``, never trained on) is placed and
viewed as in training, rendered at full resolution with its own colours and the
default light, and detected like any camera image. A keypoint is correct when it lies
within ``fraction`` of the diagonal of the object's 2D bounding box (that of the mask)
from its true projection (PCK); occluded keypoints count like visible ones.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .. import objects
from .cropping import mask_bounds
from .data import full_view, held_out_indices, place
from .detection import detect
from .model import TrainedModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PckResult:
    """``pck`` the fraction of correct keypoints, ``median_px`` the median pixel error and
    ``errors`` (views, K) pixel errors, over ``views`` full images and ``count`` keypoints."""

    pck: float
    median_px: float
    errors: np.ndarray

    @property
    def views(self) -> int:
        return len(self.errors)

    @property
    def count(self) -> int:
        return self.errors.size


def pck(model: TrainedModel, object_class: str, instances: int | Iterable[int] = 10,
        views_per_instance: int = 4, seed: int = 0, fraction: float = 0.1) -> PckResult:
    """PCK@``fraction`` and median pixel error on held-out ``instances`` (a count of held-out
    instances from ``HELD_OUT_START`` on, or explicit indices), ``views_per_instance``
    random full images of each."""
    start = time.perf_counter()
    indices = held_out_indices(instances) if isinstance(instances, int) else list(instances)
    rng = np.random.default_rng([seed, objects.OBJECT_CLASSES.index(object_class), 1])
    view_errors: list[np.ndarray] = []      # per view: the keypoints' pixel errors (K,)
    view_diagonals: list[float] = []        # per view: the diagonal of the object's mask (px)
    for index in indices:
        instance = objects.make_instance(object_class, index)
        for _ in range(views_per_instance):
            placement = place(instance, rng)
            view = full_view(placement)
            truth = placement.camera.project(placement.keypoints())[0]
            found = detect(model, view)
            view_errors.append(np.linalg.norm(found.uv - truth, axis=1))
            low, high = mask_bounds(view.mask)
            view_diagonals.append(float(np.linalg.norm(high - low)))
    errors, diagonals = np.array(view_errors), np.array(view_diagonals)
    score = float(np.mean(errors <= fraction * diagonals[:, None]))
    result = PckResult(score, float(np.median(errors)), errors)
    log.info("%s on %d held-out views: PCK@%.2g %.3f, median error %.2f px (%.0f s)", object_class, result.views,
             fraction, score, result.median_px, time.perf_counter() - start)
    return result
