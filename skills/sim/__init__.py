"""The cell kit every task domain builds its simulated cell from: pybullet and a Franka Panda.

Public surface: ``Physics`` (the one facade on a pybullet client: bodies by name,
poses, contacts, stepping; lift tests use it too) and ``SimSettings``, ``Panda`` (IK,
joint targets, coupled fingers), ``PandaCell`` and ``Gripper`` (``cell``, ``gripper``),
and the motion primitives of ``motion``.
"""

from __future__ import annotations

from . import bullet  # noqa: F401 (first: pybullet imported without its build-time line)
from .motion import JointLimits, JointTrajectory, LineLimits, TimedPath, arc, interpolate, line
from .panda import HOME, IKSolution, Panda
from .physics import Contact, Physics
from .settings import SimSettings

__all__ = ["Contact", "HOME", "IKSolution", "JointLimits", "JointTrajectory", "LineLimits", "Panda", "Physics",
           "SimSettings", "TimedPath", "arc", "interpolate", "line"]
