"""The person's hand at the handover zone: a kinematic palm with two pads that close on what is presented.

Hand frame (world-aligned at the handover point, metres): the pads close along y, the
palm stands behind them at +x (away from the robot, whose base is at the origin), z up.
The palm is the static base of a small multibody (mass 0: it moves only when
:meth:`PersonHand.move_to` teleports it); the two pads are prismatic links driven by
position motors, each from ``GAP / 2`` off the centre (open) towards the centre. Until
it reaches for a tool the hand waits ``WAITING`` away from the handover point, clear of
what the robot brings there.

A grasp is made like the Panda's in the beam cell: once both pads touch one tool, a
fixed constraint joins the tool to the palm and the pads stop where they are. What the
hand then holds is reported as the part of the tool's mesh between the pads
(:class:`Hold`, object frame), for the handle check of a handover.

Where the person takes a presented tool: :func:`free_stretch` (the longest stretch of its
handle the robot's fingers leave free) and :func:`grip_pose` (the pads around its middle,
the palm on the far side from the robot's hand).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.se3 import Pose
from joinery.skills.sim.physics import Physics

PAD = (0.020, 0.004, 0.015)
"""Half extents (m) of a pad along the hand's x, y (its thickness) and z."""
PALM = (0.010, 0.060, 0.025)
"""Half extents (m) of the palm."""
GAP = 0.10
"""Gap (m) between the pads when open."""
PAD_MASS = 0.05
PAD_FORCE = 15.0
"""Force (N) of each pad's motor."""
PAD_SPEED = 0.15
"""Closing speed (m/s) of each pad."""
WAITING = Pose.translation_only(0.30, 0.0, 0.20)
"""Where the hand waits (m, in the handover point's frame): beyond it and above, out of the robot's way."""
HOLD_FORCE = 300.0
"""Largest force (N) of the constraint that holds a tool."""
TOUCH = 0.0005
"""Largest pad-to-tool distance (m) that counts as touching."""
REACH = (-PALM[0] - PAD[0], 0.0, 0.0)
"""Where (hand frame, m) the pads' centre is: the middle of what the hand closes on."""
STRETCH_GAP = 2 * PAD[2]
"""A gap (m) along the handle wider than the pads splits its free points into two stretches."""
ROOM = 0.06
"""Least length (m) of a free stretch of handle the person takes a tool by: room for a whole hand
around the handle (a palm is 7-9 cm wide), not just for the simulated pads."""


@dataclass(frozen=True)
class Hold:
    """What the hand holds: the tool, and its mesh vertices between the pads (object frame, (N, 3) m)."""

    tool: str
    points: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        """Centre (object frame, m) of the held part."""
        return self.points.mean(axis=0)


class PersonHand:
    """The hand as body ``name`` of ``physics`` for the handover point ``pose`` (world), open, waiting
    (at ``pose @ WAITING``)."""

    def __init__(self, physics: Physics, pose: Pose, name: str = "person"):
        self.physics, self.name = physics, name
        bullet = physics.bullet
        palm = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=PALM)
        pad = bullet.createCollisionShape(bullet.GEOM_BOX, halfExtents=PAD)
        palm_look = bullet.createVisualShape(bullet.GEOM_BOX, halfExtents=PALM, rgbaColor=[0.9, 0.7, 0.6, 1])
        pad_look = bullet.createVisualShape(bullet.GEOM_BOX, halfExtents=PAD, rgbaColor=[0.8, 0.5, 0.4, 1])
        offset = GAP / 2 + PAD[1]
        self.uid = physics.create_body(
            name, 0.0, palm, palm_look, pose @ WAITING,
            linkMasses=[PAD_MASS, PAD_MASS], linkCollisionShapeIndices=[pad, pad],
            linkVisualShapeIndices=[pad_look, pad_look],
            linkPositions=[[-PALM[0] - PAD[0], offset, 0.0], [-PALM[0] - PAD[0], -offset, 0.0]],
            linkOrientations=[[0, 0, 0, 1]] * 2, linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2, linkParentIndices=[0, 0],
            linkJointTypes=[bullet.JOINT_PRISMATIC] * 2, linkJointAxis=[[0, -1, 0], [0, 1, 0]])
        self.pads = (0, 1)
        for joint in self.pads:
            bullet.changeDynamics(self.uid, joint, lateralFriction=1.0)
        self._hold: Hold | None = None
        self._constraint: int | None = None
        self._closing = False
        self._drive(0.0)

    def _drive(self, travel: float) -> None:
        bullet = self.physics.bullet
        for joint in self.pads:
            bullet.setJointMotorControl2(self.uid, joint, bullet.POSITION_CONTROL, targetPosition=float(travel),
                                         force=PAD_FORCE, maxVelocity=PAD_SPEED)

    # -- state ----------------------------------------------------------------
    def pose(self) -> Pose:
        """World pose of the hand frame."""
        return self.physics.pose(self.name)

    def gap(self) -> float:
        """Gap (m) between the pads' inner faces."""
        return float(GAP - sum(self.physics.joint_positions(self.name, self.pads)))

    def holding(self) -> Hold | None:
        """What the hand holds, None when it holds nothing."""
        return self._hold

    # -- commands -------------------------------------------------------------
    def move_to(self, pose: Pose) -> None:
        """Teleport the hand (and what it holds follows through its constraint)."""
        self.physics.set_pose(self.name, pose)

    def close(self) -> None:
        """Start closing the pads; :meth:`update` makes the grasp when both touch a tool."""
        self._closing = True
        self._drive(GAP / 2)

    def open(self) -> str | None:
        """Let go of what is held and open the pads; returns the released tool's name."""
        self._closing = False
        released = self._hold.tool if self._hold else None
        if self._constraint is not None:
            self.physics.unfix(self._constraint)
        self._constraint, self._hold = None, None
        self._drive(0.0)
        return released

    def update(self, tools: dict[str, tuple[np.ndarray, Pose]]) -> None:
        """After a step: grasp the tool both pads touch, if closing and holding nothing.

        ``tools``: name → (mesh vertices in the object frame, the body's ``frame_in_com``).
        """
        if not self._closing or self._hold is not None:
            return
        for name in sorted(tools):
            if all(self.physics.closest(self.name, name, TOUCH, link_a=pad) for pad in self.pads):
                self._attach(name, *tools[name])
                return

    def _attach(self, name: str, vertices: np.ndarray, frame_in_com: Pose) -> None:
        physics, bullet = self.physics, self.physics.bullet
        relative = physics.pose(self.name).inverse() @ physics.pose(name)
        cid = physics.fix(name, self.name, HOLD_FORCE, at=relative.to_pybullet())
        travel = physics.joint_positions(self.name, self.pads)
        for joint, at in zip(self.pads, travel, strict=True):
            bullet.setJointMotorControl2(self.uid, joint, bullet.POSITION_CONTROL, targetPosition=float(at),
                                         force=PAD_FORCE, maxVelocity=PAD_SPEED)
        self._constraint = cid
        self._hold = Hold(name, self._between(vertices, relative @ frame_in_com))

    def _between(self, vertices: np.ndarray, object_in_hand: Pose) -> np.ndarray:
        """The vertices (object frame) that lie between the pads' inner faces, inside their footprint."""
        local = object_in_hand.transform(vertices)
        x0 = -PALM[0] - 2 * PAD[0]
        half = self.gap() / 2
        inside = ((local[:, 0] >= x0) & (local[:, 0] <= -PALM[0]) & (np.abs(local[:, 1]) <= half + TOUCH)
                  & (np.abs(local[:, 2]) <= PAD[2]))
        return vertices[inside]


@dataclass(frozen=True)
class Stretch:
    """A stretch of a tool's handle the hand may take: the handle's axis (object frame, unit)
    and the stretch's points (object frame, (N, 3) m)."""

    axis: np.ndarray
    points: np.ndarray

    @property
    def length(self) -> float:
        """Length (m) of the stretch along the axis."""
        return float(np.ptp(self.points @ self.axis))


def free_stretch(handle: np.ndarray, free: np.ndarray) -> Stretch:
    """The longest stretch of ``free`` points of a handle (``handle``: all its points; object
    frame, (N, 3) and (M, 3) m, M > 0) along the handle's principal axis; gaps wider than
    ``STRETCH_GAP`` split stretches."""
    axis = np.linalg.svd(handle - handle.mean(axis=0), full_matrices=False)[2][0]
    along = free @ axis
    order = np.argsort(along)
    splits = np.flatnonzero(np.diff(along[order]) > STRETCH_GAP) + 1
    stretch = max(np.split(order, splits), key=lambda s: float(np.ptp(along[s])))
    return Stretch(axis, free[stretch])


def grip_pose(tool: Pose, stretch: Stretch, behind: np.ndarray) -> Pose:
    """The hand's world pose that puts its pads around the middle of ``stretch`` of a tool at
    world pose ``tool``: the hand's z along the handle, the pads closing across it, the palm
    on the side of world direction ``behind`` (away from the robot's hand)."""
    along = stretch.points @ stretch.axis
    off = np.abs(along - (along.min() + along.max()) / 2)
    part = stretch.points[off <= max(PAD[2], float(off.min()))]  # what the pads span, at least the nearest ring
    z = tool.rotation_matrix @ stretch.axis
    x = behind - (behind @ z) * z
    hand = Pose.from_axes(x, z, tool.transform(part.mean(axis=0)))
    return hand.shifted(-(hand.rotation_matrix @ np.asarray(REACH)))
