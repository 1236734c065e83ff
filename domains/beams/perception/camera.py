"""The beam cell's fixed cameras: noisy D415 depth of the cell as it is now, segmented by body.

Three cameras (``camera_placements.CAMERAS``, or the task file's ``cameras``): two beyond
the table's far corners, 0.7 m up, one looking at the assembly area and one at the input
area, diagonally, so that a beam lying along either table axis shows a side face; the
third behind the robot, 0.9 m up, looking at the assembly area, for the end faces the
others see edge on. Fixed rather than on the wrist: the executive observes
after every action, and a fixed camera sees the cell wherever the robot is, without a
motion the plan would have to make. The views are ray cast (open3d, through
``perception.render.Scene``): the table, every beam (its boxes; the base beam too, as
an occluder), every peg (a 16-sided prism) and the Panda (its collision hulls, link by
link, so the arm hides what it stands over), then D415 depth noise
(``perception.noise.sigma_mm``) at the variance of the mean of ``FRAMES`` frames.

Which body a pixel shows comes from the ray caster (standing in for an instance
segmenter that knows each part by its colour); pixels on a silhouette, whose depth
differs from a neighbour's by more than ``EDGE``, are dropped as mixed pixels, as a
real sensor's flying pixels would be.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from joinery.domains.beams.cell.scene import PEG_LENGTH, PEG_RADIUS, beam_boxes, beam_frame_in_com
from joinery.domains.beams.cell.world import ROBOT, SimWorld
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.perception.camera import D415, Camera, look_at
from joinery.perception.grasping._meshfiles import read_obj
from joinery.perception.mesh import Mesh
from joinery.perception.noise import MAX_INCIDENCE, sigma_mm
from joinery.perception.primitives import box, lathe
from joinery.perception.render import Scene
from joinery.se3 import Pose

from .camera_placements import CAMERAS, Placements

SCALE = 0.5
"""The cameras' resolution as a share of the D415's 1280 × 720; each view is the central square of
the image (360 × 360 pixels, 38° wide), which holds the cell: 44 % fewer rays than the whole image
for the same pixels on the things."""
FRAMES = 4
"""Depth frames averaged per view (the D415's temporal filter; the cell is at rest when observed)."""
EDGE = 0.004
"""A pixel whose depth differs from a neighbour's by more than this (m) is a mixed pixel."""
MARGIN = 2
"""Pixels cast around each thing's projected box, beyond the one its silhouette test looks at."""
MIN_IN_VIEW = 0.5
"""Share of a thing's corners that must lie inside some camera's image where it starts and ends."""


@dataclass(frozen=True)
class CellView:
    """One noisy view, as far as the things go: the pixels that returned a point on a thing, by
    ``labels`` (index into ``CellCameras.things``, in order) and their world ``points`` (N, 3) in
    that order."""

    camera: Camera
    labels: np.ndarray
    world_points: np.ndarray

    def points(self, index: int) -> np.ndarray:
        """The world points (N, 3) of body ``index`` in this view."""
        start, end = np.searchsorted(self.labels, [index, index + 1])
        return self.world_points[start:end]


class CellCameras:
    """The cameras of a task's cell and the meshes they see; ``capture`` views the world."""

    def __init__(self, task: BeamTask, cameras: Placements = CAMERAS):
        self.task = task
        self.placements = cameras
        self.things = (*task.assembly.movable, *task.assembly.pegs)
        """The bodies the views segment, in index order."""
        full = D415.scaled(SCALE)
        intrinsics = full.cropped((full.width - full.height) / 2, 0, full.height, full.height)
        self.cameras = tuple(Camera(intrinsics, look_at(np.array(eye), np.array(target))) for eye, target in cameras)
        v, u = np.mgrid[0:intrinsics.height, 0:intrinsics.width]
        pixels = np.stack([u.ravel(), v.ravel()], axis=1).astype(float)
        self._rays = [camera.rays(pixels) for camera in self.cameras]
        """Per camera: ray origins and unit directions (H·W, 3) of its pixels."""
        centre = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy], axis=-1)
        self._depth_per_range = 1.0 / np.sqrt(1.0 + np.square(centre).sum(axis=-1))
        """z-depth of a pixel per metre along its ray."""
        self._hulls: list[tuple[int, Mesh]] | None = None
        """The Panda's collision hulls per link, in the link's centre-of-mass frame (read once)."""

    @cached_property
    def meshes(self) -> dict[str, Mesh]:
        """Each beam's and peg's surface in its own frame (as ``SimWorld.pose`` places it)."""
        meshes = {}
        for name in self.task.assembly.components:
            beam = self.task.assembly.beam(name)
            com_in_own = beam_frame_in_com(beam, self.task.geometry.placements[name].z_sign).inverse().matrix()
            middle = beam.span_mm / 2000  # the boxes as create_beam places them about the centre of mass
            boxes = [box(2 * np.asarray(b.half_extents), (b.centre_x - middle, 0.0, 0.0)) for b in beam_boxes(beam)]
            meshes[name] = Mesh.joined(boxes).transformed(com_in_own)
        peg = lathe([(0.0, 0.0), (PEG_RADIUS, 0.0), (PEG_RADIUS, PEG_LENGTH), (0.0, PEG_LENGTH)], segments=16)
        meshes.update({name: peg for name in self.task.assembly.pegs})
        return meshes

    def coverage_problems(self) -> list[str]:
        """What the cameras miss of the task, checked before a run: every beam and peg must lie
        at least ``MIN_IN_VIEW`` inside some camera's image where it starts (its input location)
        and ends (its target), so must a peg standing on each table spot (where things are set
        down or dropped), and every camera must see some of them (no occlusion counted)."""
        graph, problems = self.task.graph, []
        seen_by = np.zeros(len(self.cameras), dtype=bool)
        for name in self.things:
            for kind in (LocationKind.INPUT, LocationKind.TARGET):
                location = graph.owned(name, kind)
                points = self.meshes[name].transformed(graph.object_poses[(name, location)].matrix()).vertices
                shares = np.array([_in_image(camera, points).mean() for camera in self.cameras])
                seen_by |= shares > 0
                if shares.max() < MIN_IN_VIEW:
                    problems.append(f"{name} at {location} is outside every camera's view (at most "
                                    f"{100 * shares.max():.0f} % of it in one camera's image)")
        spots = [loc for loc in graph.locations if loc.kind is LocationKind.TABLE] if self.task.assembly.pegs else []
        for spot in spots:
            peg = self.meshes[self.task.assembly.pegs[0]]
            standing = Pose.translation_only(float(spot.pose.position[0]), float(spot.pose.position[1]), 0.0)
            share = max(_in_image(camera, peg.transformed(standing.matrix()).vertices).mean()
                        for camera in self.cameras)
            if share < MIN_IN_VIEW:
                problems.append(f"the table spot {spot.name} is outside every camera's view (at most "
                                f"{100 * share:.0f} % of a peg standing there in one camera's image)")
        for index in np.flatnonzero(~seen_by):
            eye, target = self.placements[index]
            problems.append(f"camera {index + 1} (eye {list(eye)}, target {list(target)}) sees none of the beams "
                            f"and pegs where they start or end")
        return problems

    def _robot(self, world: SimWorld) -> Mesh:
        """The Panda's collision hulls where its links are now."""
        if self._hulls is None:
            self._hulls = _link_hulls(world)
        frames = {link: (world.physics.pose(ROBOT) if link < 0 else _link_com(world, link)).matrix()
                  for link in {link for link, _ in self._hulls}}
        return Mesh.joined([mesh.transformed(frames[link]) for link, mesh in self._hulls])

    def capture(self, world: SimWorld, rng: np.random.Generator) -> list[CellView]:
        """A noisy view from every camera of the cell as it is now."""
        scene, owner, corners = self._scene(world)
        return [self._view(scene, owner, camera, rays, _near_things(camera, corners), rng)
                for camera, rays in zip(self.cameras, self._rays, strict=True)]

    def _scene(self, world: SimWorld) -> tuple[Scene, np.ndarray, list[np.ndarray]]:
        """The cell as it is now to cast rays at; the thing each of its parts belongs to (-1: the base
        beam's and the robot's), and the corners (8, 3) of each thing's box."""
        parts = [self.meshes[name].transformed(world.pose(name).matrix()) for name in self.things]
        owner = np.concatenate([np.full(len(m.part_names), i) for i, m in enumerate(parts)])
        base = self.task.assembly.base
        unlabelled = [self.meshes[base].transformed(world.pose(base).matrix()), self._robot(world)]
        joined = Mesh.joined([*parts, *unlabelled])
        owner = np.concatenate([owner, np.full(sum(len(m.part_names) for m in unlabelled), -1)])
        scene = Scene(joined, np.eye(4), np.full((len(joined.part_names), 3), 0.7))
        return scene, owner, [_box_corners(part.vertices) for part in parts]

    def _view(self, scene: Scene, owner: np.ndarray, camera: Camera, rays: tuple[np.ndarray, np.ndarray],
              cast: np.ndarray, rng: np.random.Generator) -> CellView:
        """The view through ``camera``, casting the rays of the pixels ``cast`` (flat indices: every
        pixel that may show a thing, and its neighbours)."""
        origins, directions = rays
        hits = scene.cast(origins[cast], directions[cast])
        shape = self._depth_per_range.shape
        hit = np.isfinite(hits["t"])
        depth = np.zeros(shape)  # the true depth; 0 where nothing returned, or no ray was cast
        depth.ravel()[cast] = np.where(hit, hits["t"], 0.0) * self._depth_per_range.ravel()[cast]
        noise = rng.standard_normal(shape).ravel()  # drawn for every pixel: the same noise whatever is in view
        # only the pixels on things are wanted (not the table, the base beam or the robot)
        local = np.flatnonzero(hit & scene.is_object(hits["geometry"]) & ~_silhouettes(depth).ravel()[cast])
        body = owner[scene.mesh.parts[hits["triangle"][local]]]
        local, body = local[body >= 0], body[body >= 0]
        seen = cast[local]
        incidence = np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", directions[seen], hits["normal"][local])), 0.0,
                                      1.0))
        true = depth.ravel()[seen]
        # the mean of FRAMES frames: 1/sqrt(FRAMES) of one frame's noise
        sigma = sigma_mm(true * 1000.0, incidence, camera.intrinsics.fx) / 1000.0 / np.sqrt(FRAMES)
        noisy = true + noise[seen] * sigma
        returned = (incidence <= MAX_INCIDENCE) & (noisy > 0)
        order = np.argsort(body[returned], kind="stable")
        shown, depths = seen[returned][order], noisy[returned][order]
        points = origins[shown] + directions[shown] * (depths / self._depth_per_range.ravel()[shown])[:, None]
        return CellView(camera, body[returned][order], points)


def _box_corners(vertices: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of the axis-aligned box around ``vertices``."""
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])


def _near_things(camera: Camera, corners: list[np.ndarray]) -> np.ndarray:
    """The pixels (flat indices, in order) that may show a thing whose box has ``corners``, with
    ``MARGIN`` pixels around (a pixel's silhouette test looks at its neighbours); the whole image
    for a box that reaches behind the camera."""
    k = camera.intrinsics
    near = np.zeros((int(k.height), int(k.width)), dtype=bool)
    for box_corners in corners:
        uv, z = camera.project(box_corners)
        if np.any(z <= 0.0):
            near[:] = True
            break
        (u0, v0), (u1, v1) = np.floor(uv.min(axis=0)) - MARGIN, np.ceil(uv.max(axis=0)) + MARGIN
        near[max(int(v0), 0):max(int(v1) + 1, 0), max(int(u0), 0):max(int(u1) + 1, 0)] = True
    return np.flatnonzero(near)


def _in_image(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Which world points (N, 3) project into the camera's image, in front of it."""
    uv, z = camera.project(points)
    k = camera.intrinsics
    return (z > 0.05) & (uv[:, 0] >= 0) & (uv[:, 0] < k.width) & (uv[:, 1] >= 0) & (uv[:, 1] < k.height)


def _silhouettes(depth: np.ndarray) -> np.ndarray:
    """Pixels beside a jump of more than ``EDGE`` in the true depth, on its far side (mixed pixels)."""
    mixed = np.zeros(depth.shape, dtype=bool)
    down, right = np.diff(depth, axis=0), np.diff(depth, axis=1)
    mixed[1:] |= down > EDGE
    mixed[:-1] |= -down > EDGE
    mixed[:, 1:] |= right > EDGE
    mixed[:, :-1] |= -right > EDGE
    return mixed


def _link_com(world: SimWorld, link: int) -> Pose:
    """World pose of a Panda link's centre-of-mass frame (where its collision shapes are given)."""
    state = world.physics.bullet.getLinkState(world.physics.uid(ROBOT), link, computeForwardKinematics=True)
    return Pose.from_quaternion(state[0], state[1])


def _link_hulls(world: SimWorld) -> list[tuple[int, Mesh]]:
    """The convex pieces of the Panda's collision meshes, each in its link's centre-of-mass frame."""
    bullet, uid = world.physics.bullet, world.physics.uid(ROBOT)
    hulls = []
    for link in range(-1, bullet.getNumJoints(uid)):
        for shape in bullet.getCollisionShapeData(uid, link):
            path = shape[4].decode()
            if path.endswith(".obj"):
                local = Pose.from_quaternion(shape[5], shape[6]).matrix()
                hulls += [(link, Mesh.solid(vertices, triangles).transformed(local))
                          for vertices, triangles in read_obj(Path(path))]
    return hulls
