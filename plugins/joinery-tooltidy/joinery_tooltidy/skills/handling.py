"""The motions of one grasp: ``attempt`` (the fingers open to the approach gap, a joint motion
to the pregrasp, a line in, the fingers closed: the world attaches whatever tool both touch)
and ``lift`` (straight up). Shared by the pick-up and the turn-over."""

from __future__ import annotations

import logging

import numpy as np

from joinery.errors import SimulationError
from joinery.skills.arm import (
    Gen,
    close_fingers,
    commanded_pose,
    free_limits,
    insert_limits,
    joint_move,
    line_move,
    open_fingers,
)

from .context import TidyContext
from .grasps import PandaGrasp

log = logging.getLogger(__name__)


def attempt(context: TidyContext, tool: str, grasp: PandaGrasp) -> Gen[str | None]:
    """Execute one candidate up to the closed fingers; None when T is grasped, else why not
    (the gripper then is back at the pregrasp, fingers open)."""
    world = context.world
    yield from open_fingers(context, grasp.opening)
    try:
        yield from joint_move(context, grasp.approach)
    except SimulationError as exc:
        return f"pregrasp out of reach ({exc})"
    inward = yield from line_move(context, grasp.pose, insert_limits(context))
    if inward.reached:
        gap = yield from close_fingers(context, attach=world.grasp_touched)
        if world.held() is not None:
            return None
        why = f"the fingers closed to {gap * 1000:.1f} mm on nothing they could hold"
    else:
        why = f"the line in stopped: {inward.message}"
    yield from open_fingers(context, grasp.opening)
    yield from line_move(context, grasp.approach, free_limits(context))
    return why


def lift(context: TidyContext, height: float) -> Gen[str | None]:
    """Raise the gripper ``height`` m straight up; where the line meets the arm's limits, the rest
    by a joint motion (the tool is clear of the table by then). None when up, else why not."""
    up = commanded_pose(context).shifted(np.array([0.0, 0.0, height]))
    line = yield from line_move(context, up, free_limits(context))
    if line.reached:
        return None
    log.info("lift: %s; the rest by a joint motion", line.message)
    try:
        yield from joint_move(context, up)
    except SimulationError as exc:
        return f"{line.message}; {exc}"
    return None
