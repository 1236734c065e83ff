"""Free motions: ``move_f(robot, location)`` and ``move_local(robot, location)``.

``move_f`` goes exactly to the gripper pose of its location (routing through the
``above_*`` waypoints is the planner's business): jerk-limited joint motion far
from the table, vertical Cartesian lines where a pose is near it. ``move_local``
is a short closed-loop servo onto a location from near it. Success: the measured
gripper pose within the reach tolerance of the location's pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.skills.context import SkillContext
from joinery.errors import SimulationError
from joinery.se3 import pose_error
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import move_to, servo

LOCAL_RANGE = 0.03
"""move_local only starts this close (m) to its location."""


def _reached(context: SkillContext, location: str, extra: str = "") -> SkillOutcome:
    goal = context.location_pose(location)
    d, a = pose_error(context.world.gripper_pose(), goal)
    ok = d <= context.settings.reach_tolerance and a <= context.settings.angle_tolerance
    verdict = "reached" if ok else "missed"
    return SkillOutcome(ok, f"{verdict} {location}: {d * 1000:.2f} mm, {np.degrees(a):.2f} deg{extra}",
                        {"position_error": d, "angle_error": a})


@dataclass(frozen=True)
class MoveF:
    """Move the gripper to a fine location."""

    name: str = "move_f"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, location = call.unpack("robot", "location")
        goal = context.location_pose(location)
        try:
            result = yield from move_to(context, goal)
        except SimulationError as exc:
            return SkillOutcome(False, f"cannot move to {location}: {exc}")
        return _reached(context, location, "" if result.reached else f" ({result.message})")


@dataclass(frozen=True)
class MoveLocal:
    """Servo the gripper onto a location it is already near."""

    name: str = "move_local"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, location = call.unpack("robot", "location")
        goal = context.location_pose(location)
        d, _ = pose_error(context.world.gripper_pose(), goal)
        if d > LOCAL_RANGE:
            return SkillOutcome(False, f"{location} is {d * 1000:.0f} mm away: too far for move_local")
        yield from servo(context, goal, context.settings.insert_speed, context.settings.reach_tolerance / 4, 3.0)
        return _reached(context, location)
