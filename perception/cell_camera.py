"""Simulated D415 depth cameras looking at a cell: noisy depth of the bodies a domain wants seen.

A domain hands :meth:`DepthCameras.capture` the bodies of the cell as they are now
(:class:`Body`: a mesh, its world pose, its owner), the Panda's collision hulls among
them where the arm should hide what it stands over (:class:`PandaHulls`). The views are
ray cast (open3d, through ``perception.render.Scene``, which adds the table top at z = 0),
only near the labelled bodies: a pixel outside every labelled body's projected box (and
``Sensor.margin`` around) is not cast and returns nothing. D415 depth noise
(``perception.noise.sigma_mm``) is drawn at the variance of the mean of
``Sensor.frames`` frames, one draw for every pixel whatever is in view, so the same
generator state gives the same noise; no return beyond ``MAX_INCIDENCE``.

Which body a pixel shows comes from the ray caster (standing in for an instance
segmenter); with ``Sensor.edge`` set, pixels on a silhouette, whose true depth differs
from a neighbour's by more than it, return nothing, as a real sensor's mixed pixels.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from joinery.se3 import Pose
from joinery.skills.sim.panda import Panda

from .camera import Camera
from .grasping._meshfiles import read_obj
from .mesh import Mesh
from .noise import MAX_INCIDENCE, sigma_mm
from .render import Scene

log = logging.getLogger(__name__)

UNLABELLED = -1
"""The owner of a body that hides others but whose pixels are not wanted (and of the table)."""


@dataclass(frozen=True)
class Body:
    """A mesh the cameras see: ``mesh`` in the body's own frame, placed by ``pose`` (world);
    its pixels are labelled ``owner`` (``UNLABELLED``: an occluder only)."""

    mesh: Mesh
    pose: Pose
    owner: int = UNLABELLED

    def placed(self) -> Mesh:
        """The mesh in the world."""
        return self.mesh.transformed(self.pose.matrix())


@dataclass(frozen=True)
class Sensor:
    """How the cameras measure: ``frames`` depth frames averaged per view (the D415's temporal
    filter, for a cell at rest), the silhouette jump ``edge`` (m; None: no mixed pixels dropped)
    and the ``margin`` (pixels) cast around each labelled body's projected box."""

    frames: int = 1
    edge: float | None = None
    margin: int = 2


@dataclass(frozen=True)
class DepthView:
    """One noisy view: z-``depth`` (H, W) m (0: no return, or no ray cast), the ``owner`` (H, W)
    of the body each ray hit (``UNLABELLED`` on the table, on occluders and where nothing was
    hit), and the world ``points`` (N, 3) of the labelled pixels that returned, by ``labels``
    (their owners, ascending; in pixel order within one owner)."""

    camera: Camera
    depth: np.ndarray
    owner: np.ndarray
    labels: np.ndarray
    world_points: np.ndarray

    def points(self, owner: int) -> np.ndarray:
        """The world points (N, 3) of body ``owner`` in this view."""
        start, end = np.searchsorted(self.labels, [owner, owner + 1])
        return self.world_points[start:end]


class PandaHulls:
    """The convex pieces of a Panda's collision meshes, read once, as bodies where a Panda's links are now."""

    def __init__(self, panda: Panda):
        physics = panda.physics
        self._hulls: list[tuple[int, Mesh]] = []
        """Each piece's link and the piece in the link's centre-of-mass frame."""
        for link in range(-1, physics.bullet.getNumJoints(panda.uid)):
            for shape in physics.bullet.getCollisionShapeData(panda.uid, link):
                path = shape[4].decode()
                if path.endswith(".obj"):
                    local = Pose.from_quaternion(shape[5], shape[6]).matrix()
                    self._hulls += [(link, Mesh.solid(vertices, triangles).transformed(local))
                                    for vertices, triangles in read_obj(Path(path))]

    def bodies(self, panda: Panda) -> list[Body]:
        """Every piece where its link of ``panda`` (this one or another of the same model) is now, unlabelled."""
        physics = panda.physics
        frames = {}
        for link in {link for link, _ in self._hulls}:
            if link < 0:
                frames[link] = physics.pose(panda.name)
            else:
                state = physics.bullet.getLinkState(panda.uid, link, computeForwardKinematics=True)
                frames[link] = Pose.from_quaternion(state[0], state[1])
        return [Body(mesh, frames[link]) for link, mesh in self._hulls]


class DepthCameras:
    """Fixed ``cameras`` measuring as ``sensor`` says; ``capture`` views a cell's bodies."""

    def __init__(self, cameras: Sequence[Camera], sensor: Sensor = Sensor()):
        self.cameras = tuple(cameras)
        self.sensor = sensor
        self._rays = []
        """Per camera: ray origins and unit directions (H·W, 3) of its pixels, and the z-depth (H, W)
        of a pixel per metre along its ray."""
        for camera in self.cameras:
            k = camera.intrinsics
            v, u = np.mgrid[0:k.height, 0:k.width]
            pixels = np.stack([u.ravel(), v.ravel()], axis=1).astype(float)
            centre = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy], axis=-1)
            self._rays.append((*camera.rays(pixels), 1.0 / np.sqrt(1.0 + np.square(centre).sum(axis=-1))))

    def capture(self, bodies: Sequence[Body], rng: np.random.Generator) -> list[DepthView]:
        """A noisy view from every camera of ``bodies`` (and the table top)."""
        start = time.perf_counter()
        scene, owner, corners = _scene(bodies)
        views = [_view(scene, owner, camera, rays, _near(camera, corners, self.sensor.margin), self.sensor, rng)
                 for camera, rays in zip(self.cameras, self._rays, strict=True)]
        log.debug("%d views of %d bodies: %d labelled points in %.3f s", len(views), len(bodies),
                  sum(len(view.labels) for view in views), time.perf_counter() - start)
        return views


def _scene(bodies: Sequence[Body]) -> tuple[Scene, np.ndarray, list[np.ndarray]]:
    """The bodies where they are, to cast rays at; the owner of each of its parts, and the corners
    (8, 3) of each labelled body's box."""
    placed = [body.placed() for body in bodies]
    joined = Mesh.joined(placed)
    owner = np.concatenate([np.full(len(m.part_names), b.owner) for b, m in zip(bodies, placed, strict=True)])
    corners = [_box_corners(m.vertices) for b, m in zip(bodies, placed, strict=True) if b.owner != UNLABELLED]
    return Scene(joined, np.eye(4), np.full((len(joined.part_names), 3), 0.7)), owner, corners


def _view(scene: Scene, owner: np.ndarray, camera: Camera, rays: tuple[np.ndarray, np.ndarray, np.ndarray],
          cast: np.ndarray, sensor: Sensor, rng: np.random.Generator) -> DepthView:
    """The view through ``camera``, casting the rays of the pixels ``cast`` (flat indices, ascending)."""
    origins, directions, depth_per_range = rays
    hits = scene.cast(origins[cast], directions[cast])
    shape = depth_per_range.shape
    hit = np.isfinite(hits["t"])
    true = np.zeros(shape)  # the true depth; 0 where nothing returned, or no ray was cast
    true.ravel()[cast] = np.where(hit, hits["t"], 0.0) * depth_per_range.ravel()[cast]
    noise = rng.standard_normal(shape).ravel()  # drawn for every pixel: the same noise whatever is in view
    body = np.full(shape, UNLABELLED)
    on = np.flatnonzero(hit & scene.is_object(hits["geometry"]))
    body.ravel()[cast[on]] = owner[scene.mesh.parts[hits["triangle"][on]]]
    local = np.flatnonzero(hit if sensor.edge is None else hit & ~_silhouettes(true, sensor.edge).ravel()[cast])
    seen = cast[local]
    incidence = np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", directions[seen], hits["normal"][local])), 0.0, 1.0))
    measured = true.ravel()[seen]
    # the mean of ``frames`` frames: 1/sqrt(frames) of one frame's noise
    sigma = sigma_mm(measured * 1000.0, incidence, camera.intrinsics.fx) / 1000.0 / np.sqrt(sensor.frames)
    noisy = measured + noise[seen] * sigma
    returned = (incidence <= MAX_INCIDENCE) & (noisy > 0)
    depth = np.zeros(shape)
    depth.ravel()[seen[returned]] = noisy[returned]
    shown = np.flatnonzero((body >= 0) & (depth > 0))
    order = np.argsort(body.ravel()[shown], kind="stable")
    shown = shown[order]
    points = origins[shown] + directions[shown] * (depth.ravel()[shown] / depth_per_range.ravel()[shown])[:, None]
    return DepthView(camera, depth, body, body.ravel()[shown], points)


def _box_corners(vertices: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of the axis-aligned box around ``vertices``."""
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])


def _near(camera: Camera, corners: list[np.ndarray], margin: int) -> np.ndarray:
    """The pixels (flat indices, in order) that may show a body whose box has ``corners``, with
    ``margin`` pixels around (a pixel's silhouette test looks at its neighbours); the whole image
    for a box that reaches behind the camera."""
    k = camera.intrinsics
    near = np.zeros((int(k.height), int(k.width)), dtype=bool)
    for box_corners in corners:
        uv, z = camera.project(box_corners)
        if np.any(z <= 0.0):
            near[:] = True
            break
        (u0, v0), (u1, v1) = np.floor(uv.min(axis=0)) - margin, np.ceil(uv.max(axis=0)) + margin
        near[max(int(v0), 0):max(int(v1) + 1, 0), max(int(u0), 0):max(int(u1) + 1, 0)] = True
    return np.flatnonzero(near)


def _silhouettes(depth: np.ndarray, edge: float) -> np.ndarray:
    """Pixels beside a jump of more than ``edge`` in the true depth, on its far side (mixed pixels)."""
    mixed = np.zeros(depth.shape, dtype=bool)
    down, right = np.diff(depth, axis=0), np.diff(depth, axis=1)
    mixed[1:] |= down > edge
    mixed[:-1] |= -down > edge
    mixed[:, 1:] |= right > edge
    mixed[:, :-1] |= -right > edge
    return mixed
