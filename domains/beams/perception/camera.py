"""The beam cell's fixed cameras: noisy D415 depth of the cell as it is now, segmented by body.

Three cameras (``camera_placements.CAMERAS``, or the task file's ``cameras``): two beyond
the table's far corners, 0.7 m up, one looking at the assembly area and one at the input
area, diagonally, so that a beam lying along either table axis shows a side face; the
third behind the robot, 0.9 m up, looking at the assembly area, for the end faces the
others see edge on. Fixed rather than on the wrist: the executive observes
after every action, and a fixed camera sees the cell wherever the robot is, without a
motion the plan would have to make.

The views come from ``perception.cell_camera`` (ray cast near the things, D415 noise):
the cell hands it every beam (its boxes) and peg (a 16-sided prism), labelled by its
index in ``CellCameras.things``, the base beam and the Panda (its collision hulls, link
by link, so the arm hides what it stands over) as unlabelled occluders, and asks for the
mean of ``FRAMES`` frames and mixed pixels dropped at silhouettes deeper than ``EDGE``.
This module owns only that choice, the cameras' placement and resolution, and the check
that they cover the task (``coverage_problems``).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from joinery.domains.beams.cell.scene import PEG_LENGTH, PEG_RADIUS, beam_boxes, beam_frame_in_com
from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.perception.camera import D415, Camera, look_at
from joinery.perception.cell_camera import Body, DepthCameras, DepthView, PandaHulls, Sensor
from joinery.perception.mesh import Mesh
from joinery.perception.primitives import box, lathe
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
        self._depth = DepthCameras(self.cameras, Sensor(frames=FRAMES, edge=EDGE, margin=MARGIN))
        self._hulls: PandaHulls | None = None
        """The Panda's collision hulls (read at the first capture)."""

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

    def capture(self, world: SimWorld, rng: np.random.Generator) -> list[DepthView]:
        """A noisy view from every camera of the cell as it is now: the things labelled by their index
        in ``things``; the base beam and the Panda hide what they stand over."""
        if self._hulls is None:
            self._hulls = PandaHulls(world.panda)
        base = self.task.assembly.base
        bodies = [Body(self.meshes[name], world.pose(name), index) for index, name in enumerate(self.things)]
        bodies += [Body(self.meshes[base], world.pose(base)), *self._hulls.bodies(world.panda)]
        return self._depth.capture(bodies, rng)


def _in_image(camera: Camera, points: np.ndarray) -> np.ndarray:
    """Which world points (N, 3) project into the camera's image, in front of it."""
    uv, z = camera.project(points)
    k = camera.intrinsics
    return (z > 0.05) & (uv[:, 0] >= 0) & (uv[:, 0] < k.width) & (uv[:, 1] >= 0) & (uv[:, 1] < k.height)
