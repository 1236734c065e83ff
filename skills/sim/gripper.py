"""The Panda's grasp in a simulated cell: a fixed constraint made only when both fingers touch.

A grasped body follows the hand (grasp-target link) rigidly and does not collide with the
robot while held; after ``release`` its collisions with the robot come back once it is
clear of it (``restore_collisions``, called after every step). The gripper keeps where
the hand was at every grasp and release (``grasped_at``, ``handled``), as a robot knows
its own motions. Cells (the beam cell, Tool Tidy's) own one ``Gripper`` each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from joinery.errors import SimulationError
from joinery.se3 import Pose

from .panda import EE_LINK, FINGERS, Panda
from .physics import Physics

GRASP_TOLERANCE = 0.0005
"""Largest finger-to-body distance (m) at which a grasp still attaches."""
GRASP_FORCE = 500.0
"""Largest force (N) the grasp constraint applies."""
CLEAR = 0.002
"""A released body this far (m) from the robot collides with it again."""


@dataclass(frozen=True)
class Handling:
    """A body held and let go: the hand's pose (grasp target, world) at the grasp and at the release."""

    name: str
    grasped_at: Pose
    released_at: Pose


class Gripper:
    """What the Panda (body ``robot`` of ``physics``) holds, by name."""

    def __init__(self, physics: Physics, panda: Panda, robot: str) -> None:
        self.physics, self.panda, self.robot = physics, panda, robot
        self._grasp: tuple[str, int, Pose] | None = None
        """What the hand holds, its constraint and the hand's pose when it took hold of it."""
        self._released: set[str] = set()
        self.handled: list[Handling] = []
        """Every body let go so far, in order."""

    @property
    def held(self) -> str | None:
        """The body in the hand, None when empty."""
        return self._grasp[0] if self._grasp else None

    @property
    def grasped_at(self) -> Pose | None:
        """The hand's pose when it took hold of what it holds now (None when empty)."""
        return self._grasp[2] if self._grasp else None

    def finger_distance(self, name: str) -> float:
        """Larger of the two fingers' distances to a body (0 when both touch it), metres."""
        worst = 0.0
        for finger in FINGERS:
            points = self.physics.closest(self.robot, name, 0.05, link_a=finger)
            worst = max(worst, max(min((p.distance for p in points), default=math.inf), 0.0))
        return worst

    def grasp(self, name: str, tolerance: float = GRASP_TOLERANCE) -> bool:
        """Attach ``name`` to the hand if both fingers touch it (within ``tolerance``)."""
        if self._grasp is not None:
            raise SimulationError(f"cannot grasp {name}: already holding {self._grasp[0]}")
        if self.finger_distance(name) > tolerance:
            return False
        cid = self.physics.fix(name, self.robot, GRASP_FORCE, parent_link=EE_LINK)
        self._set_robot_collision(name, False)
        self._released.discard(name)
        self.panda.command_fingers(self.panda.finger_width())
        self._grasp = (name, cid, self.panda.ee_pose())
        return True

    def release(self) -> str | None:
        """Detach the held body (it rests where it is); returns its name."""
        if self._grasp is None:
            return None
        name, cid, grasped_at = self._grasp
        self.physics.unfix(cid)
        self.handled.append(Handling(name, grasped_at, self.panda.ee_pose()))
        self._grasp = None
        self._released.add(name)
        return name

    def restore_collisions(self) -> None:
        """Let released bodies that are clear of the robot collide with it again."""
        for name in sorted(self._released):
            if not self.physics.closest(self.robot, name, CLEAR):
                self._set_robot_collision(name, True)
                self._released.discard(name)

    def _set_robot_collision(self, name: str, enabled: bool) -> None:
        for link in range(-1, self.physics.bullet.getNumJoints(self.panda.uid)):
            self.physics.set_collision(self.robot, name, enabled, link_a=link)
