"""The perception pipeline: views → pSDF surface, 2D keypoints → 3D keypoints and frames.

Its product is the thesis's three-level object representation
(:class:`PerceivedObject`): the class, the surface cloud with normals and per-point
σ, and the triangulated keypoints with the skeleton and its keypoint frames.
:func:`scan` runs it on a synthetic scene of an instance with noisy D415 views;
:func:`perceive_segment` runs it on one segment of views of a scene (its pixels in each view),
given only the segment's class.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cache

import numpy as np

from joinery.errors import PerceptionError

from .camera import D415, Camera, orbit
from .frames import KeypointFrame, link_frames
from .keypoints.detection import detect_all
from .keypoints.model import TrainedModel
from .measurement import Measurement, MeasurementSettings, measure
from .noise import add_noise
from .objects import ObjectInstance, make_instance
from .psdf import FusionSettings, PsdfVolume, SurfaceCloud
from .render import Scene, View, render
from .triangulate import triangulate

log = logging.getLogger(__name__)

MIN_PIXELS = 60
"""A view shows a segment when at least this many of its pixels are the segment's."""


@dataclass(frozen=True)
class ScanSettings:
    """Number of views, camera distance (m) and elevations (degrees, cycled) around the
    object, fusion and measurement settings, and the triangulation's outlier tolerance (m)."""

    views: int = 4
    distance: float = 0.45
    elevations: tuple[float, ...] = (30.0, 50.0, 35.0, 60.0)
    fusion: FusionSettings = field(default_factory=FusionSettings)
    measurement: MeasurementSettings = field(default_factory=MeasurementSettings)
    tolerance: float = 0.01


@dataclass(frozen=True)
class PerceivedObject:
    """Class, surface cloud, keypoints (K, 3) in world metres with their skeleton, the
    keypoint frames, for every keypoint the views its triangulation kept, and the 2D
    detections (K, 2) in every view."""

    object_class: str
    cloud: SurfaceCloud
    keypoint_names: tuple[str, ...]
    keypoints: np.ndarray
    links: tuple[tuple[int, int], ...]
    link_parts: tuple[str, ...]
    frames: tuple[KeypointFrame, ...]
    views_used: tuple[tuple[int, ...], ...]
    detections: tuple[np.ndarray, ...]


def scan_cameras(target: np.ndarray, settings: ScanSettings, rng: np.random.Generator) -> list[Camera]:
    """Views evenly spread in azimuth (random start) at the settings' elevations."""
    if settings.views < 1:
        raise PerceptionError(f"a scan needs at least one view, got {settings.views}")
    start = rng.uniform(0.0, 360.0)
    return [Camera(D415, orbit(target, settings.distance, start + 360.0 * i / settings.views,
                               settings.elevations[i % len(settings.elevations)]))
            for i in range(settings.views)]


def place(instance: ObjectInstance, rng: np.random.Generator) -> np.ndarray:
    """A random yaw of the instance about its resting pose at the world origin (4x4)."""
    yaw = rng.uniform(0.0, 2 * math.pi)
    pose = np.eye(4)
    pose[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    return pose


def capture(scene: Scene, cameras: Sequence[Camera], rng: np.random.Generator) -> list[View]:
    """Noisy D415 views of the scene."""
    return [add_noise(render(scene, camera), rng) for camera in cameras]


def reconstruct(views: Sequence[View], settings: ScanSettings = ScanSettings(),
                every_view: bool = False) -> list[SurfaceCloud]:
    """Fuse the views into a pSDF volume; the surface after the last view, or after each one."""
    volume = PsdfVolume(settings.fusion)
    clouds = []
    for number, view in enumerate(views, 1):
        measurement = measure(view, settings.measurement)
        volume.integrate(measurement.depth, measurement.sigma, measurement.camera)
        if every_view or number == len(views):
            clouds.append(volume.extract())
    return clouds


def locate_keypoints(model: TrainedModel, views: Sequence[View], tolerance: float = 0.01
                     ) -> tuple[np.ndarray, tuple[tuple[int, ...], ...], tuple[np.ndarray, ...]]:
    """Detect 2D keypoints in every view and triangulate each over the views (Eq. 2): the
    points (K, 3), the views each kept, and the detections (K, 2) of every view."""
    if len(views) < 2:
        raise PerceptionError(f"triangulating keypoints needs at least two views, got {len(views)}")
    detections = detect_all(model, views)
    points, used = [], []
    for k, name in enumerate(model.keypoint_names):
        rays = [view.camera.rays(detection.uv[[k]]) for view, detection in zip(views, detections, strict=True)]
        origins, directions = zip(*rays, strict=True)
        result = triangulate(np.concatenate(origins), np.concatenate(directions), tolerance)
        points.append(result.point)
        used.append(result.inliers)
        if len(result.inliers) < len(views):
            log.info("keypoint %s: views %s rejected", name, sorted(set(range(len(views))) - set(result.inliers)))
    return np.array(points), tuple(used), tuple(detection.uv for detection in detections)


def perceive(instance: ObjectInstance, views: Sequence[View], cloud: SurfaceCloud, model: TrainedModel,
             settings: ScanSettings = ScanSettings()) -> PerceivedObject:
    """The three-level representation of the object seen in ``views`` and fused into ``cloud``
    (class taken from ``instance``, never its geometry)."""
    if model.object_class != instance.object_class:
        raise PerceptionError(f"the keypoint model is for {model.object_class}, "
                              f"the object is a {instance.object_class}")
    keypoints, used, detected = locate_keypoints(model, views, settings.tolerance)
    frames = link_frames(keypoints, instance.links, cloud.points)
    return PerceivedObject(instance.object_class, cloud, model.keypoint_names, keypoints, instance.links,
                           instance.link_parts, frames, used, detected)


@cache
def _skeleton(object_class: str) -> ObjectInstance:
    """The class's canonical exemplar, for its keypoint names and skeleton (every instance of a class has the same)."""
    return make_instance(object_class, 0)


def perceive_segment(object_class: str, views: Sequence[View], measured: Sequence[Measurement],
                     masks: Sequence[np.ndarray], model: TrainedModel | None,
                     min_pixels: int = MIN_PIXELS) -> PerceivedObject:
    """The three-level representation of an object of ``object_class`` whose pixels (H, W) in each
    of ``views`` are ``masks``: its surface fused (pSDF) from the masked depth of each view's
    measurement (``measured``) among the views showing ``min_pixels`` of it; where two or more do
    and ``model`` is given (None: the surface only), its keypoints triangulated over them (their
    views' masks set to the segment: the detector crops there) and the keypoint frames (none, with a
    warning, when the skeleton gives none). PerceptionError when no view shows ``min_pixels``."""
    seen = [i for i, mask in enumerate(masks) if mask.sum() >= min_pixels]
    if not seen:
        raise PerceptionError(f"a {object_class} segment covers fewer than {min_pixels} pixels of every "
                              f"one of {len(masks)} view(s)")
    volume = PsdfVolume()
    for i in seen:
        volume.integrate(np.where(masks[i], measured[i].depth, 0.0), measured[i].sigma, measured[i].camera)
    surface = volume.extract()
    skeleton = _skeleton(object_class)
    keypoints = np.zeros((0, 3))
    used: tuple[tuple[int, ...], ...] = ()
    detections: tuple[np.ndarray, ...] = ()
    frames: tuple[KeypointFrame, ...] = ()
    if len(seen) >= 2 and model is not None:
        keypoints, kept, detections = locate_keypoints(model, [replace(views[i], mask=masks[i]) for i in seen])
        used = tuple(tuple(seen[j] for j in inliers) for inliers in kept)
        try:
            frames = link_frames(keypoints, skeleton.links, surface.points)
        except PerceptionError as error:
            log.warning("%s segment: no keypoint frames (%s)", object_class, error)
    elif model is not None:
        log.warning("%s segment: seen in %d view(s), no keypoints triangulated", object_class, len(seen))
    return PerceivedObject(object_class, surface, skeleton.keypoint_names, keypoints, skeleton.links,
                           skeleton.link_parts, frames, used, detections)


@dataclass(frozen=True)
class Scan:
    """A synthetic scan: the instance's pose, the views, the surface (after each view, or after
    the last one only) and the result."""

    pose: np.ndarray
    views: tuple[View, ...]
    clouds: tuple[SurfaceCloud, ...]
    perceived: PerceivedObject
    seconds: float


def scan(instance: ObjectInstance, model: TrainedModel, settings: ScanSettings = ScanSettings(),
         seed: int = 0, every_view: bool = False) -> Scan:
    """Place the instance, capture noisy views around it and perceive it; ``every_view`` keeps
    the surface after each view (for the uncertainty figure), not just the last."""
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    pose = place(instance, rng)
    scene = Scene(instance.mesh, pose, instance.colours)
    low, high = scene.mesh.bounds()
    views = capture(scene, scan_cameras((low + high) / 2, settings, rng), rng)
    clouds = reconstruct(views, settings, every_view)
    perceived = perceive(instance, views, clouds[-1], model, settings)
    seconds = time.perf_counter() - start
    log.info("scanned %s %d: %d views, %d surface points, %.2f s", instance.object_class, instance.index,
             len(views), len(clouds[-1]), seconds)
    return Scan(pose, tuple(views), tuple(clouds), perceived, seconds)
