"""Free motion of the Panda in the Tool Tidy cell: ``move_f(R, L)``.

The goal is the gripper pose of fine location L as believed (``TidyContext.location_pose``:
over a pocket, with a tool in hand, it already places the tool's estimated frame).

- Empty hand: ``arm.move_to`` (joint motions high up, vertical lines near the table).
- A tool in hand: Cartesian lines, so the tool stays level all the way (where a line meets the
  arm's limits, the rest by a joint motion, which may tilt it on the way). Over the pocket
  locations the goal keeps the tool level by construction; elsewhere the goal orientation is
  the held tool's now, levelled (its estimated yaw kept) through the grasp in hand
  (``HeldGrasp.gripper_in_tool``). Between two pocket locations of one pocket the line is vertical.

Success: the measured gripper pose within the reach tolerance (``ArmSettings``) of the goal,
and a tool held at the start still held.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import Gen, PathResult, free_limits, joint_move, line_move, move_to

from ..cell.world import yaw_of
from ..perception.belief import HeldGrasp
from .context import TidyContext

log = logging.getLogger(__name__)

DOMAINS = ("tooltidy",)


def levelled(gripper: Pose, held: HeldGrasp) -> Pose:
    """The gripper pose at ``gripper``'s position that puts the held tool's estimated frame level
    (its z up), keeping the tool's estimated yaw."""
    tool = gripper @ held.gripper_in_tool.inverse()
    yaw = yaw_of(tool)
    c, s = math.cos(yaw), math.sin(yaw)
    level = Pose.from_rotation(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), tool.position)
    goal = level @ held.gripper_in_tool
    return Pose.from_rotation(goal.rotation_matrix, gripper.position)


def goal_pose(context: TidyContext, location: str, held: HeldGrasp | None) -> Pose:
    """Where ``move_f`` puts the gripper at ``location`` (see the module docstring)."""
    goal = context.location_pose(location)
    if held is None or (context.model().locations[location].area == "board" and location != "above_board"):
        return goal
    return levelled(Pose.from_rotation(context.world.gripper_pose().rotation_matrix, goal.position), held)


def carry(context: TidyContext, goal: Pose) -> Gen[PathResult]:
    """The gripper, a tool in hand, to ``goal`` by a Cartesian line; where the line meets the arm's
    limits, the rest by a joint motion (``SimulationError`` when that is out of reach too)."""
    result = yield from line_move(context, goal, free_limits(context))
    if not result.reached:
        log.info("carry: %s; the rest by a joint motion", result.message)
        yield from joint_move(context, goal)
        result = PathResult(True)
    return result


@dataclass(frozen=True)
class MoveF:
    """``move_f(R, L)``: the gripper to fine location L (a held tool kept level)."""

    name: str = "move_f"
    domains: tuple[str, ...] = DOMAINS

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, location = call.unpack("robot", "location")
        world, held = context.world, context.belief.held
        holding = world.held()
        goal = goal_pose(context, location, held if holding is not None else None)
        start = context.world.time
        try:
            if holding is None:
                result = yield from move_to(context, goal)
            else:
                result = yield from carry(context, goal)
        except SimulationError as exc:
            return SkillOutcome(False, f"cannot move to {location}: {exc}")
        d, a = pose_error(world.gripper_pose(), goal)
        seconds = context.world.time - start
        data = {"position_error": d, "angle_error": a, "seconds": seconds}
        if holding is not None and world.held() != holding:
            return SkillOutcome(False, f"the tool in hand was lost on the way to {location}", data)
        ok = d <= context.settings.reach_tolerance and a <= context.settings.angle_tolerance
        context.belief.at = location if ok else None
        why = "" if result.reached else f" ({result.message})"
        return SkillOutcome(ok, f"{'reached' if ok else 'missed'} {location}: {d * 1000:.2f} mm, "
                                f"{math.degrees(a):.2f} deg after {seconds:.2f} s{why}", data)
