"""Re-alignment: ``push(robot, beam)`` drives a misaligned beam back to its target.

From near the beam the open hand moves onto the beam's grasp link where the
observer believes the beam is (``SkillContext.seen_pose``: the cameras' estimate
in a camera run), grasps it, unseats it, carries it onto its nominal target pose,
reseats it and lets go. A beam believed within half the tolerance is left alone;
a pinned beam cannot move, so it is only checked. Success is geometric: the
beam's pose error against its target within the tolerance (the simulation's
report; the executive's next observation is what it acts on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.skills.context import SkillContext
from joinery.se3 import pose_error
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import (
    close_fingers,
    commanded_pose,
    correct_held,
    grip_transform,
    insert_limits,
    line_move,
    open_fingers,
    ready_width,
)

REACH = 0.02
"""The hand only goes for a beam whose grasp link is this close (m)."""


def _verdict(context: SkillContext, beam: str, how: str) -> SkillOutcome:
    d, a = context.pose_error(beam)
    ok = context.settings.placed(d, a)
    return SkillOutcome(ok, f"{beam} {how}: {d * 1000:.2f} mm, {np.degrees(a):.2f} deg from its target",
                        {"position_error": d, "angle_error": a})


@dataclass(frozen=True)
class Push:
    """Bring an assembled beam back onto its target pose."""

    name: str = "push"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, beam = call.unpack("robot", "beam")
        world, s = context.world, context.settings
        if world.held() is not None:
            return SkillOutcome(False, f"cannot push {beam}: holding {world.held()}")
        seen = context.seen_pose(beam)
        d, a = pose_error(seen, context.target_pose(beam))
        if d <= s.position_tolerance / 2 and a <= s.angle_tolerance / 2:
            return _verdict(context, beam, "already aligned")
        if world.pinned_beams(beam):
            return _verdict(context, beam, f"pinned by {', '.join(world.pinned_beams(beam))}, not moved")
        grasp_pose = seen @ context.nominal_grasp(beam)
        gap, _ = pose_error(commanded_pose(context), grasp_pose)
        if gap > REACH:
            return SkillOutcome(False, f"{beam} is {gap * 1000:.0f} mm from the hand: too far to push")
        limits = insert_limits(context)
        yield from open_fingers(context, ready_width(context))
        result = yield from line_move(context, grasp_pose, limits)
        if not result.reached:
            return SkillOutcome(False, f"cannot reach {beam}: {result.message}")
        yield from close_fingers(context, attach=lambda: context.world.grasp(beam))
        if world.held() != beam:
            yield from open_fingers(context, ready_width(context))
            return SkillOutcome(False, f"cannot take hold of {beam} to push it")
        world.unseat(beam)
        target = context.target_pose(beam)
        grip = grip_transform(context, beam)
        result = yield from line_move(context, target @ grip, limits)
        yield from correct_held(context, beam, target, limits)
        world.seat(beam, at=target)
        world.release()
        yield from open_fingers(context, ready_width(context))
        return _verdict(context, beam, "pushed back" if result.reached else f"push stopped ({result.message})")
