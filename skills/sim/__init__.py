"""The simulated cell: a pybullet world of the task's beams and pegs and a Franka Panda.

Public surface: ``Physics`` (the one facade on a pybullet client: bodies by name,
poses, contacts, stepping; lift tests use it too), ``SimWorld`` (the cell, on its own
``Physics``) and ``SimSettings``, ``Panda`` (IK, joint targets, coupled fingers), the
motion primitives of ``motion`` and the body geometry of ``scene``.
"""

from __future__ import annotations

from . import bullet  # noqa: F401 (first: pybullet imported without its build-time line)
from .motion import JointLimits, JointTrajectory, LineLimits, TimedPath, arc, interpolate, line
from .panda import HOME, IKSolution, Panda
from .physics import Contact, Physics
from .scene import AXIS_HEIGHT, HOLE_CLEARANCE, PEG_LENGTH, PEG_RADIUS, PROFILE, Body
from .settings import SimSettings
from .world import ROBOT, TABLE, PegState, SimWorld

__all__ = ["AXIS_HEIGHT", "Body", "Contact", "HOLE_CLEARANCE", "HOME", "IKSolution", "JointLimits",
           "JointTrajectory", "LineLimits", "PEG_LENGTH", "PEG_RADIUS", "PROFILE", "Panda", "PegState", "Physics",
           "ROBOT", "SimSettings", "SimWorld", "TABLE", "TimedPath", "arc", "interpolate", "line"]
