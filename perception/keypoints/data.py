"""Rendered training and evaluation samples of one object class.

Training uses the exemplar (instance 0) and instances 1..n of a family; held-out
evaluation instances start at :data:`HELD_OUT_START` and are never trained on.
A sample places the instance on the table (random yaw, small xy shift), looks at it
from a random orbit (azimuth, elevation 20–75°, distance 0.35–0.6 m, farther for objects
over 25 cm) through the D415 intrinsics and keeps the square crop the detector would
take from the full image's mask. Training crops are rendered directly at the network's
input size (only the crop is ray cast) with a slightly jittered window, jittered colours
and a random light; their keypoint targets are pixel positions on the heatmap grid (occluded ones too).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from .. import objects
from ..camera import D415, Camera, orbit
from ..render import LIGHT, Scene, View, render
from .cropping import Window, masked, projected_window

log = logging.getLogger(__name__)

HELD_OUT_START = 1000
"""First instance index of the held-out evaluation instances."""

ELEVATION_DEG = (20.0, 75.0)
DISTANCE_M = (0.35, 0.6)
"""Camera distance range for objects up to ``FIT_DIAGONAL_M``; larger ones are seen from
proportionally farther away so that they mostly fit in the image."""
FIT_DIAGONAL_M = 0.25
SHIFT_M = 0.03
"""Largest xy shift of the object from the orbit's centre."""


@dataclass(frozen=True)
class Placement:
    """One instance on the table seen by one camera: ``pose`` (4x4 object to world)."""

    instance: objects.ObjectInstance
    pose: np.ndarray
    camera: Camera

    def keypoints(self) -> np.ndarray:
        """The instance's keypoints (K, 3) in the world (metres)."""
        k = self.instance.keypoints
        return k @ self.pose[:3, :3].T + self.pose[:3, 3]

    def vertices(self) -> np.ndarray:
        return self.instance.mesh.transformed(self.pose).vertices


@dataclass(frozen=True)
class Samples:
    """Training crops: images (N, S, S, 3) uint8 with black background, masks (N, S, S)
    and keypoints (N, K, 2) in heatmap pixels (a heatmap of side ``heatmap_size``)."""

    images: np.ndarray
    masks: np.ndarray
    keypoints: np.ndarray
    heatmap_size: int


def training_indices(instances: int) -> list[int]:
    """The exemplar and ``instances`` family members: 0, 1, ..., instances."""
    return list(range(instances + 1))


def held_out_indices(count: int) -> list[int]:
    return list(range(HELD_OUT_START, HELD_OUT_START + count))


def distance_range(instance: objects.ObjectInstance) -> tuple[float, float]:
    """Camera distances (metres) for ``instance``: :data:`DISTANCE_M` scaled up for objects
    whose bounding-box diagonal exceeds :data:`FIT_DIAGONAL_M` (a dustpan, a hammer)."""
    factor = max(1.0, instance.mesh.diagonal() / FIT_DIAGONAL_M)
    return DISTANCE_M[0] * factor, DISTANCE_M[1] * factor


def place(instance: objects.ObjectInstance, rng: np.random.Generator) -> Placement:
    """A random placement on the table and a random orbit camera looking about its centre."""
    yaw = rng.uniform(0, 2 * math.pi)
    c, s = math.cos(yaw), math.sin(yaw)
    pose = np.eye(4)
    pose[:2, :2] = [[c, -s], [s, c]]
    low, high = instance.mesh.bounds()
    centre = pose[:3, :3] @ ((low + high) / 2)
    pose[:2, 3] = rng.uniform(-SHIFT_M, SHIFT_M, 2) - centre[:2]
    target = np.array([0.0, 0.0, centre[2]])
    eye = orbit(target, rng.uniform(*distance_range(instance)), rng.uniform(0, 360), rng.uniform(*ELEVATION_DEG))
    return Placement(instance, pose, Camera(D415, eye))


def jitter_window(window: Window, rng: np.random.Generator, shift: float = 0.04, scale: float = 0.07) -> Window:
    """The window moved by up to ``shift`` of its side and scaled by a factor within
    exp(±``scale``) (log-uniform), so the object stays inside it."""
    side = window.side * math.exp(rng.uniform(-scale, scale))
    centre = np.array([window.left, window.top]) + window.side / 2 + rng.uniform(-shift, shift, 2) * window.side
    return Window(float(centre[0] - side / 2), float(centre[1] - side / 2), side)


def _jittered_colours(colours: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    gain = rng.normal(1.0, 0.12, colours.shape)
    return np.clip(colours * gain + rng.normal(0, 0.04, colours.shape), 0.02, 1.0)


def _random_light(rng: np.random.Generator) -> np.ndarray:
    azimuth, elevation = rng.uniform(0, 2 * math.pi), math.radians(rng.uniform(25, 90))
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                     math.sin(elevation)])


def render_crop(placement: Placement, window: Window, size: int, colours: np.ndarray,
                light: np.ndarray = LIGHT) -> tuple[np.ndarray, np.ndarray]:
    """Render only ``window`` of the placement's full image at size x size: the masked
    colour crop (S, S, 3) uint8 and its mask (S, S); pixels beyond the full image count
    as background, as they do when a full image is cropped."""
    scene = Scene(placement.instance.mesh, placement.pose, colours)
    camera = placement.camera.with_intrinsics(window.intrinsics(D415, size))
    view = render(scene, camera, light=light)
    u, v = window.grid(size)
    inside_u = (u >= -0.5) & (u < D415.width - 0.5)
    inside_v = (v >= -0.5) & (v < D415.height - 0.5)
    mask = view.mask & inside_v[:, None] & inside_u[None, :]
    return masked(view.rgb, mask), mask


def training_samples(object_class: str, instances: int, views: int, size: int, heatmap_size: int,
                     rng: np.random.Generator) -> Samples:
    """``views`` rendered crops of every training instance of ``object_class``."""
    start = time.perf_counter()
    images, masks, keypoints = [], [], []
    for index in training_indices(instances):
        instance = objects.make_instance(object_class, index)
        for _ in range(views):
            placement = place(instance, rng)
            window = jitter_window(projected_window(placement.camera, placement.vertices()), rng)
            image, mask = render_crop(placement, window, size, _jittered_colours(instance.colours, rng),
                                      _random_light(rng))
            heat_camera = placement.camera.with_intrinsics(window.intrinsics(D415, heatmap_size))
            images.append(image)
            masks.append(mask)
            keypoints.append(heat_camera.project(placement.keypoints())[0])
    samples = Samples(np.stack(images), np.stack(masks), np.stack(keypoints).astype(np.float32), heatmap_size)
    log.info("rendered %d training crops of %s (%d instances) in %.1f s", len(images), object_class,
             instances + 1, time.perf_counter() - start)
    return samples


def full_view(placement: Placement) -> View:
    """The placement's full D415 image (default light, the instance's own colours)."""
    return render(Scene(placement.instance.mesh, placement.pose, placement.instance.colours), placement.camera)
