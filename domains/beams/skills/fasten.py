"""Fastening: ``fasten(robot, male_joint, female_joint, peg)`` by a force-guided spiral search.

The held peg is lowered from its approach location towards its hole where the
plan believes it is (the target location and the planned grasp of the peg, not
the peg's measured pose in the hand). Beside the hole it meets the beams' top
surface (``SimWorld.hole_reaction``): the peg then keeps a light force on the
surface and follows an Archimedean spiral outwards until it drops into the hole,
and is pushed to depth. Success is geometric: depth reached, lateral error within
the clearance and the peg still held; the peg is then released and pinned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.cell.scene import PROFILE
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.skills.context import SkillContext
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import insert_limits, line_move, open_fingers, ready_width, settle, wait

START_ABOVE = 0.003
"""The search starts with the peg this far above the surface (m)."""
DESCENT_SPEED = 0.01
"""Free descent speed of the peg (m/s)."""
FORCE_GAIN = 0.004
"""Force regulator: height change per newton of force error per second (m/(N s))."""
CONTACT = 0.3
"""A reaction above this (N) means the peg touches the surface."""
END_MARGIN = 0.0005
"""The peg stops this far (m) above full depth (its bottom at the table)."""


@dataclass(frozen=True)
class Fasten:
    """Insert the held peg into the holes of its connection and pin them."""

    name: str = "fasten"
    domains: tuple[str, ...] = ("beams",)

    def run(self, context: SkillContext, call: SkillCall) -> SkillRun:
        _robot, male_joint, female_joint, peg = call.unpack("robot", "male_joint", "female_joint", "peg")
        world, s = context.world, context.settings
        c = context.world.connection_of(peg)
        if (c.male_joint, c.female_joint) != (male_joint, female_joint):
            return SkillOutcome(False, f"{call}: {peg} pins {c.male_joint} to {c.female_joint}")
        if world.held() != peg:
            return SkillOutcome(False, f"{call}: not holding {peg} (holding {world.held() or 'nothing'})")
        nominal = context.location_pose(context.location_of(peg, LocationKind.TARGET))
        surface_lift = PROFILE + START_ABOVE
        start = nominal.shifted(np.array([0.0, 0.0, surface_lift]))
        reached = yield from line_move(context, start, insert_limits(context))
        if not reached.reached:
            return SkillOutcome(False, f"{peg} cannot reach its hole: {reached.message}")
        panda = world.panda
        z_end = float(nominal.position[2]) + END_MARGIN
        z = float(start.position[2])
        theta, radius, found, searched = 0.0, 0.0, False, False
        xy = np.zeros(2)
        q_prev = panda.target.copy()
        started = world.time
        while world.time - started < s.timeout:
            force = world.hole_reaction(peg)
            state = world.peg_state(peg)
            if state.in_hole and state.depth > 0.001:
                found = True
            elif found and not state.in_hole:
                found = False  # slipped out of the hole while going down: search on
            if found:
                z = max(z_end, z - DESCENT_SPEED * context.dt)
            elif force < CONTACT:
                z -= DESCENT_SPEED * context.dt
            else:
                z += FORCE_GAIN * (force - s.press_force) * context.dt
                searched = True
                theta += s.spiral_speed * context.dt / max(radius, 0.0005)
                radius = s.spiral_pitch * theta / (2 * math.pi)
                if radius > s.spiral_radius:
                    break
                xy = radius * np.array([math.cos(theta), math.sin(theta)])
            if z < z_end:
                z = z_end
            goal = nominal.shifted(np.array([xy[0], xy[1], z - float(nominal.position[2])]))
            solution = panda.ik(goal, seed=q_prev)
            panda.command(solution.q, (solution.q - q_prev) / context.dt)
            q_prev = solution.q
            yield
            if found and z <= z_end:
                break
        yield from settle(context)
        state = world.peg_state(peg)
        held = world.held() == peg
        ok = state.depth >= s.peg_depth and state.in_hole and held
        data = {"depth": state.depth, "lateral_error": state.lateral_error, "search_radius": radius,
                "searched": searched, "seconds": world.time - started}
        summary = (f"{peg}: depth {state.depth * 1000:.1f} mm, lateral {state.lateral_error * 1000:.2f} mm"
                   f"{f', spiral to {radius * 1000:.2f} mm' if searched else ''}")
        if not ok:
            why = "not held" if not held else ("hole not found" if not state.in_hole else "too shallow")
            return SkillOutcome(False, f"{summary}: {why}", data)
        world.release()
        yield from open_fingers(context, ready_width(context))
        world.pin(peg)
        yield from wait(context, 0.05)
        return SkillOutcome(True, f"{summary}: pinned", data)
