"""The simulated cell: a pybullet world of the task's beams and pegs and a Franka Panda.

Public surface: ``SimWorld`` and ``SimSettings`` (the facade owning the pybullet
client), ``Panda`` (IK, joint targets, coupled fingers), the motion primitives of
``motion`` and the body geometry of ``scene``.
"""

from __future__ import annotations

from .motion import JointLimits, JointTrajectory, LineLimits, TimedPath, arc, interpolate, line
from .panda import HOME, IKSolution, Panda
from .scene import AXIS_HEIGHT, HOLE_CLEARANCE, PEG_LENGTH, PEG_RADIUS, PROFILE, Body
from .world import ROBOT, TABLE, PegState, SimSettings, SimWorld

__all__ = ["AXIS_HEIGHT", "Body", "HOLE_CLEARANCE", "HOME", "IKSolution", "JointLimits", "JointTrajectory",
           "LineLimits", "PEG_LENGTH", "PEG_RADIUS", "PROFILE", "Panda", "PegState", "ROBOT", "SimSettings",
           "SimWorld", "TABLE", "TimedPath", "arc", "interpolate", "line"]
