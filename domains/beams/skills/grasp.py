"""Grasping: ``pick_up_f(robot, part)`` and ``putdown_f(robot, part)``.

The part is a beam's grasp link (its beam is the thing picked) or a peg. A pick
opens the fingers, descends vertically to the height of the thing's grasp,
closes the coupled fingers and attaches the thing only if both fingers touch it
(``SimWorld.grasp``): an empty spot fails. A putdown releases the thing where it
is and opens the fingers; it succeeds when the hand is empty and the thing rests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.skills.context import SkillContext
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import close_fingers, commanded_pose, insert_limits, line_move, open_fingers, ready_width, wait

DESCENT_RANGE = 0.05
"""A pick descends at most this far (m) to the thing's grasp height."""
REST_SPEED = 0.01
"""A released thing moving slower than this (m/s) rests."""


@dataclass(frozen=True)
class PickUpF:
    """Grasp a beam by its grasp link, or a peg, at the robot's location."""

    name: str = "pick_up_f"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, part = call.unpack("robot", "part")
        thing = context.thing_of(part)
        world = context.world
        if world.held() is not None:
            return SkillOutcome(False, f"cannot pick up {thing}: holding {world.held()}")
        yield from open_fingers(context, ready_width(context))
        grasp_height = float((world.pose(thing) @ context.nominal_grasp(thing)).position[2])
        here = commanded_pose(context)
        drop = grasp_height - float(here.position[2])
        if 1e-4 < abs(drop) <= DESCENT_RANGE:
            yield from line_move(context, here.shifted(np.array([0.0, 0.0, drop])), insert_limits(context))
        width = yield from close_fingers(context, attach=lambda: context.world.grasp(thing))
        if world.held() != thing:
            distance = world.finger_distance(thing)
            yield from open_fingers(context, ready_width(context))
            return SkillOutcome(False, f"nothing to grasp: the fingers closed to {width * 1000:.1f} mm, "
                                       f"{thing} is {distance * 1000:.1f} mm from them",
                                {"finger_width": width})
        yield from wait(context, 0.05)
        ok = world.held() == thing
        return SkillOutcome(ok, f"holding {thing} (fingers at {width * 1000:.1f} mm)" if ok else f"lost {thing}",
                            {"finger_width": width})


@dataclass(frozen=True)
class PutdownF:
    """Release the held thing where it is."""

    name: str = "putdown_f"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, part = call.unpack("robot", "part")
        thing = context.thing_of(part)
        world = context.world
        if world.held() != thing:
            return SkillOutcome(False, f"cannot put {thing} down: holding {world.held() or 'nothing'}")
        before = world.pose(thing).position
        world.release()
        yield from open_fingers(context, ready_width(context))
        yield from wait(context, 0.1)
        speed = float(np.linalg.norm(world.velocity(thing)[0]))
        moved = float(np.linalg.norm(world.pose(thing).position - before))
        ok = world.held() is None and speed < REST_SPEED
        return SkillOutcome(ok, f"released {thing}: moved {moved * 1000:.1f} mm, "
                                f"{'resting' if speed < REST_SPEED else f'moving at {speed:.3f} m/s'}",
                            {"moved": moved, "speed": speed})
