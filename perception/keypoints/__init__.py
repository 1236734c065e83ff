"""Semantic 2D keypoints of an object class from one colour image.

A small stacked hourglass network per class (:mod:`.network`) is trained on crops
rendered from the class's procedural family (:mod:`.data`, :mod:`.training`); detection
crops a full image around the object's mask (:mod:`.cropping`), takes the last stack's
heatmaps and decodes their peaks to sub-pixel full-image coordinates (:mod:`.heatmaps`,
:mod:`.detection`); :mod:`.evaluate` scores a model on held-out instances (PCK).

Public surface::

    TrainSettings, TrainedModel, models_directory, model_path      (model)
    train, load_or_train                                           (training)
    Detection, detect, detect_all                                  (detection)
    Window, crop_window, crop                                      (cropping)
    PckResult, pck                                                 (evaluate)
    HELD_OUT_START                                                 (data)
"""

from __future__ import annotations

from .cropping import Window, crop, crop_window
from .data import HELD_OUT_START
from .detection import Detection, detect, detect_all
from .evaluate import PckResult, pck
from .model import TrainedModel, TrainSettings, model_path, models_directory
from .training import load_or_train, train

__all__ = ["HELD_OUT_START", "Detection", "PckResult", "TrainSettings", "TrainedModel", "Window", "crop",
           "crop_window", "detect", "detect_all", "load_or_train", "model_path", "models_directory",
           "pck", "train"]
