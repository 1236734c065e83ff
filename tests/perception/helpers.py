"""Shared test values: a tiny keypoint network and rigid transforms written out by hand."""

from __future__ import annotations

import math

import numpy as np

from joinery.perception.keypoints.model import TrainSettings

TINY = TrainSettings(instances=1, views=4, steps=3, batch=4, channels=8, stacks=2, depth=2,
                     input_size=32, heatmap_size=16)
"""A keypoint network that trains in about a second: for plumbing, not accuracy."""


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation by ``angle`` about ``axis``, independent of the code under test."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def pose_of(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """The 4x4 pose of a rotation and a translation."""
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, translation
    return pose
