"""Rigid bodies built from the beam model: beams of boxes, cylindrical pegs, the table.

Frames (world frame: robot base at the origin, z up, metres):

- A beam's own frame is the one of ``domains/beams/model/geometry.py`` (x along the beam
  from its first hole, z its peg axis, y = z × x) at table level, as in
  ``LocationGraph.object_poses``; its axis runs ``AXIS_HEIGHT`` above that frame,
  in world z. The body's base frame (what pybullet reports) is the beam's centre
  of mass on its axis; ``Body.frame_in_com`` maps one onto the other.
- A peg's own frame is at the centre of its bottom face, z along its axis.

A beam is one rigid body: one 20 mm square box per link at its centre and one box
per joint around its hole, closing the gaps between links. Shapes are symmetric
about the beam axis, so a beam turned over about x fills the same volume.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING

import numpy as np

from joinery.domains.beams.model.assembly import Beam
from joinery.se3 import Pose
from joinery.skills.sim.physics import Physics

if TYPE_CHECKING:
    from joinery.domains.beams.planning.task import BeamTask

PROFILE = 0.020
"""Side of the square extrusion (m)."""
AXIS_HEIGHT = PROFILE / 2
"""Height of a beam's axis above the table (m)."""
END_OVERHANG = 0.010
"""How far an end joint's block reaches beyond its hole (m)."""
BEAM_DENSITY = 0.5
"""Mass per metre of beam (kg/m)."""
PEG_RADIUS = 0.004
PEG_LENGTH = 0.040
PEG_MASS = 0.016
HOLE_CLEARANCE = 0.0005
"""Radial clearance between a peg and its hole (m)."""

LINK_COLOUR = (0.75, 0.75, 0.78, 1.0)
JOINT_COLOUR = (0.35, 0.35, 0.40, 1.0)
BASE_COLOUR = (0.55, 0.45, 0.35, 1.0)
PEG_COLOUR = (0.85, 0.65, 0.15, 1.0)


@dataclass(frozen=True)
class Box:
    """A box of a beam in the beam's own frame: centre along x (m) and half extents (m)."""

    centre_x: float
    half_extents: tuple[float, float, float]
    joint: bool


@dataclass(frozen=True)
class Body:
    """A body in the world: ``uid`` in its ``Physics``, ``frame_in_com`` as described above."""

    name: str
    kind: str
    """"beam", "peg", "table" or "robot"."""
    uid: int
    frame_in_com: Pose = Pose()
    width: float = 0.0
    """Extent across the gripper fingers when grasped (m)."""


def beam_boxes(beam: Beam) -> list[Box]:
    """Boxes of a beam along its axis, links first then joints (metres)."""
    half = PROFILE / 2
    boxes = [Box(link.centre_mm / 1000, (link.length_mm / 2000, half, half), False) for link in beam.links]
    for joint in beam.joints:
        hole = joint.position_mm / 1000
        offset = joint.part.offset_mm / 1000
        behind = END_OVERHANG if beam.is_first(joint) else offset
        ahead = END_OVERHANG if beam.is_last(joint) else offset
        boxes.append(Box(hole + (ahead - behind) / 2, ((ahead + behind) / 2, half, half), True))
    return boxes


def beam_frame_in_com(beam: Beam, z_sign: int) -> Pose:
    """The beam's own frame seen from its centre of mass (middle of its span, on its axis)."""
    return Pose.translation_only(-beam.span_mm / 2000, 0.0, -z_sign * AXIS_HEIGHT)


def create_beam(physics: Physics, beam: Beam, pose: Pose, z_sign: int, fixed: bool) -> Body:
    """A beam body named after the beam whose own frame lies at ``pose``; ``fixed`` makes it
    static (mass 0)."""
    boxes = beam_boxes(beam)
    middle = beam.span_mm / 2000
    positions = [[b.centre_x - middle, 0.0, 0.0] for b in boxes]
    extents = [list(b.half_extents) for b in boxes]
    colours = [(JOINT_COLOUR if b.joint else (BASE_COLOUR if fixed else LINK_COLOUR)) for b in boxes]
    bullet = physics.bullet
    collision = bullet.createCollisionShapeArray([bullet.GEOM_BOX] * len(boxes), halfExtents=extents,
                                                 collisionFramePositions=positions)
    visual = bullet.createVisualShapeArray([bullet.GEOM_BOX] * len(boxes), halfExtents=extents,
                                           visualFramePositions=positions, rgbaColors=colours)
    length = sum(b.half_extents[0] * 2 for b in boxes)
    frame_in_com = beam_frame_in_com(beam, z_sign)
    com = pose @ frame_in_com.inverse()
    uid = physics.create_body(beam.name, 0.0 if fixed else BEAM_DENSITY * length, collision, visual, com)
    return Body(beam.name, "beam", uid, frame_in_com, PROFILE)


def create_peg(physics: Physics, name: str, pose: Pose) -> Body:
    """A cylindrical peg named ``name`` standing with its bottom face at ``pose``."""
    bullet = physics.bullet
    collision = bullet.createCollisionShape(bullet.GEOM_CYLINDER, radius=PEG_RADIUS, height=PEG_LENGTH)
    visual = bullet.createVisualShape(bullet.GEOM_CYLINDER, radius=PEG_RADIUS, length=PEG_LENGTH, rgbaColor=PEG_COLOUR)
    frame_in_com = Pose.translation_only(0.0, 0.0, -PEG_LENGTH / 2)
    com = pose @ frame_in_com.inverse()
    uid = physics.create_body(name, PEG_MASS, collision, visual, com)
    return Body(name, "peg", uid, frame_in_com, 2 * PEG_RADIUS)


TABLE_TOP = ((0.35, -0.1), (0.75, 0.8))
"""Centre and half extents (m) of the table top as drawn: the robot, the input, intermediate
and assembly areas, and no more (pixels of floor are what the GIF's renderer spends most on)."""
TABLE_COLOUR = (0.82, 0.80, 0.76, 1.0)
TABLE_FRICTION = 1.0


def create_table(physics: Physics, name: str) -> Body:
    """The table: a slab whose top is the plane z = 0 (200 m wide for collisions, as
    pybullet_data's plane, drawn only as wide as ``TABLE_TOP``)."""
    bullet = physics.bullet
    (cx, cy), (hx, hy) = TABLE_TOP
    collision = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=[100.0, 100.0, 5.0],
                                            collisionFramePosition=[0.0, 0.0, -5.0])
    visual = bullet.createVisualShape(bullet.GEOM_BOX, halfExtents=[hx, hy, 0.005],
                                      visualFramePosition=[cx, cy, -0.005], rgbaColor=TABLE_COLOUR)
    uid = physics.create_body(name, 0.0, collision, visual)
    bullet.changeDynamics(uid, -1, lateralFriction=TABLE_FRICTION)
    return Body(name, "table", uid)


def touching_beams(task: BeamTask) -> list[tuple[str, str]]:
    """Beam pairs whose joints meet in the goal without a connection of their own (a
    cross piece's free ends against the uprights, say): their blocks interlock too."""
    assembly, hole = task.assembly, task.geometry.joint_poses
    connected = {frozenset(c.beams) for c in assembly.connections}
    pairs = set()
    for joint_a, joint_b in combinations([j.name for b in assembly.beams for j in b.joints], 2):
        a, b = sorted((assembly.beam_of_joint(joint_a), assembly.beam_of_joint(joint_b)))
        if (a != b and frozenset((a, b)) not in connected
                and np.linalg.norm(hole[joint_a].position - hole[joint_b].position) < PROFILE):
            pairs.add((a, b))
    return sorted(pairs)
