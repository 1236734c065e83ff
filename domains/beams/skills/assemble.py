"""Insertions: ``assemble_f_square|cap|through|rotate(robot, joint)``.

The held beam moves from its current pose to the pose the action ends in: along
a straight line (square, cap, through) or by a rotation about the vertical axis
through the hole of ``joint`` (rotate, from the prerotate pose). The motion is
compliant: an admittance yields to the contact force on the beam, and the motion
stops when that force exceeds ``contact_stop``. Where the action ends:

- through: the through location when the beam already has a fit to the
  assembly, else the target;
- square: the prerotate pose for a beam that still has to be rotated, else the
  target; cap and rotate: the target.

Success is geometric (the beam's pose error against that end pose within the
tolerance); a beam that ends at its target is then seated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.cell.world import ROBOT
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.skills.context import SkillContext
from joinery.se3 import Pose, pose_error
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import correct_held, follow_path, grip_transform, insert_limits, settle
from joinery.skills.sim.motion import TimedPath, arc, line

KINDS = ("square", "cap", "through", "rotate")


def _yaw(pose: Pose) -> float:
    x = pose.axis(0)
    return math.atan2(float(x[1]), float(x[0]))


@dataclass(frozen=True)
class Assemble:
    """Insert the held beam by one of its joints."""

    name: str
    kind: str
    domains: tuple[str, ...] = ("beams",)

    def end_location(self, context: SkillContext, beam: str) -> str:
        seats, _threads = context.seats(beam)
        kind = LocationKind.TARGET
        if self.kind == "through" and seats:
            kind = LocationKind.THROUGH
        elif self.kind == "square" and beam in context.task.needs_rotation:
            kind = LocationKind.PREROTATE
        return context.location_of(beam, kind)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, joint = call.unpack("robot", "joint")
        beam = context.beam_of_joint(joint)
        world, s = context.world, context.settings
        if world.held() != beam:
            return SkillOutcome(False, f"{call}: not holding {beam} (holding {world.held() or 'nothing'})")
        end = self.end_location(context, beam)
        target = context.object_pose_at(beam, end)
        start = world.pose(beam)
        grip = grip_transform(context, beam)
        limits = insert_limits(context)
        if self.kind == "rotate":
            hole = (start @ Pose.translation_only(context.task.assembly.joint(joint).position_mm / 1000, 0, 0)).position
            turn = (_yaw(target) - _yaw(start) + math.pi) % (2 * math.pi) - math.pi
            beam_path = arc(start, hole, turn, limits)
        else:
            beam_path = line(start, target, limits)
        path = TimedPath(lambda u: beam_path.pose_at(u) @ grip, beam_path.length, limits)
        offset = np.zeros(3)
        force = np.zeros(3)

        def comply() -> np.ndarray:
            force[:] = world.contact_force_vector(beam, exclude=(ROBOT,))
            wanted = force / s.compliance
            norm = float(np.linalg.norm(wanted))
            if norm > s.compliance_limit:
                wanted *= s.compliance_limit / norm
            offset[:] = 0.7 * offset + 0.3 * wanted
            return offset

        def stop() -> str | None:
            f = float(np.linalg.norm(force))
            return f"contact force {f:.0f} N" if f > s.contact_stop else None

        result = yield from follow_path(context, path, comply=comply, stop=stop)
        yield from settle(context)
        if result.reached:
            yield from correct_held(context, beam, target, limits)
        d, a = pose_error(world.pose(beam), target)
        ok = s.placed(d, a)
        final = end == context.location_of(beam, LocationKind.TARGET)
        if ok and final:
            world.seat(beam, at=target)
        how = "reached" if result.reached else f"stopped ({result.message})"
        return SkillOutcome(ok, f"{beam} {how} at {end}: {d * 1000:.2f} mm, {np.degrees(a):.2f} deg"
                                f"{', seated' if ok and final else ''}",
                            {"position_error": d, "angle_error": a, "location": end, "seated": ok and final})


def assemble_skills() -> list[Assemble]:
    return [Assemble(f"assemble_f_{kind}", kind) for kind in KINDS]
