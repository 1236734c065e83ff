"""Faults of the beam cell: after a skill succeeds, perturb the world physically (seeded).

- ``fasten``: the peg is dropped instead of pinned and lands on the intermediate table;
- ``assemble_*``: another loose beam is knocked a few millimetres out of place;
- ``pick_up_f``: the part slips out of the gripper where it was picked.
"""

from __future__ import annotations

import numpy as np

from joinery.se3 import Pose
from joinery.skills.api import SkillCall
from joinery.skills.sim.world import SimWorld

from .locations import LocationKind
from .task import BeamTask

KNOCK_M = 0.008
"""How far a knocked beam is pushed out of place."""


def perturb(call: SkillCall, world: SimWorld, task: BeamTask, rng: np.random.Generator) -> str | None:
    """Perturb the world as a fault of ``call``; return what was done (None: nothing)."""
    if call.name == "fasten":
        peg = call.args[-1]
        world.unpin(peg)
        if world.held() == peg:
            world.release()
        spot = next(loc for loc in task.graph.locations if loc.kind is LocationKind.TABLE)
        world.set_pose(peg, Pose.translation_only(spot.pose.position[0], spot.pose.position[1], 0.0))  # upright
        return f"{peg} dropped onto {spot.name}"
    if call.name.startswith("assemble_f_"):
        beam = task.assembly.beam_of_joint(call.args[-1])
        loose = [b for b in world.seated_beams() if b != beam and b != task.assembly.base and not world.is_pinned(b)]
        if not loose:
            return None
        victim = loose[int(rng.integers(len(loose)))]
        world.unseat(victim)
        angle = float(rng.uniform(0, 2 * np.pi))
        world.set_pose(victim, world.pose(victim).shifted(KNOCK_M * np.array([np.cos(angle), np.sin(angle), 0.0])))
        return f"{victim} knocked {KNOCK_M * 1000:.0f} mm out of place"
    if call.name == "pick_up_f":
        thing = world.held()
        if thing is not None:
            world.release()
            return f"{thing} slipped out of the gripper"
    return None
