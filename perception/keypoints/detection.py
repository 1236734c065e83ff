"""2D keypoints of an object in a full image: crop from the mask, heatmaps, peaks.

The crop window comes from the view's segmentation mask (:func:`cropping.crop_window`), the
crop is resampled to the network's input with the background blacked out, the last
stack's heatmaps are blurred and their peaks refined to sub-pixel precision
(:func:`heatmaps.peaks`), and the peaks are mapped back to full-image pixels.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from joinery.errors import PerceptionError

from ..render import View
from .cropping import crop, crop_window
from .heatmaps import peaks
from .model import TrainedModel

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Detection:
    """Keypoints of one view: ``uv`` (K, 2) full-image pixel coordinates (column, row) in
    the order of ``names``, ``confidence`` (K,) the network's heat at each peak (about 1
    for a sure detection, near 0 for none)."""

    names: tuple[str, ...]
    uv: np.ndarray
    confidence: np.ndarray


def detect(model: TrainedModel, view: View) -> Detection:
    """The model's keypoints in ``view``; PerceptionError when its mask is empty."""
    return detect_all(model, [view])[0]


def detect_all(model: TrainedModel, views: Sequence[View]) -> list[Detection]:
    """:func:`detect` for several views in one batch."""
    size = model.settings.input_size
    windows, crops = [], []
    for view in views:
        if not view.mask.any():
            raise PerceptionError(f"empty mask: the {model.object_class} is not in the view from the camera at "
                                  f"{np.round(view.camera.centre, 3).tolist()} m")
        window = crop_window(view.mask)
        windows.append(window)
        crops.append(crop(view, window, size))
    batch = torch.from_numpy(np.stack(crops)).permute(0, 3, 1, 2).to(torch.float32) / 255
    network = model.network
    was_training = network.training
    network.eval()
    with torch.no_grad():
        heat = network(batch)[-1]
    network.train(was_training)
    uv, confidence = peaks(heat, model.settings.blur)
    detections = []
    for window, points, score in zip(windows, uv.numpy(), confidence.numpy(), strict=True):
        full = window.to_full(points * model.settings.stride + (model.settings.stride - 1) / 2, size)
        detections.append(Detection(model.keypoint_names, full, score.astype(float)))
    return detections
