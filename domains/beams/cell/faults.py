"""Faults of the beam cell: after a skill succeeds, perturb the world physically (seeded).

- ``fasten``: the peg is dropped instead of pinned and lands on the intermediate table;
- ``assemble_*`` and ``putdown_f``: a loose beam (seated, not pinned, not in the hand: after
  a putdown in the assembly, the beam just let go) is knocked out of place: driven
  ``KNOCK_M`` sideways by a blow (``SimWorld.knock``), its seat slips and it stays where
  the blow left it (a millimetre or two short of ``KNOCK_M``: the seat holds back);
- ``pick_up_f``: the part slips out of the gripper where it was picked.
"""

from __future__ import annotations

import numpy as np

from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.se3 import Pose
from joinery.skills.api import SkillCall

KNOCK_M = 0.008
"""How far a blow drives a knocked beam."""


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
    if call.name.startswith("assemble_f_") or call.name == "putdown_f":
        loose = [b for b in world.seated_beams()
                 if b != task.assembly.base and b != world.held() and not world.is_pinned(b)]
        if not loose:
            return None
        victim = loose[int(rng.integers(len(loose)))]
        angle = float(rng.uniform(0, 2 * np.pi))
        moved = world.knock(victim, KNOCK_M * np.array([np.cos(angle), np.sin(angle), 0.0]))
        return f"{victim} knocked {moved * 1000:.1f} mm out of place"
    if call.name == "pick_up_f":
        thing = world.held()
        if thing is not None:
            world.release()
            return f"{thing} slipped out of the gripper"
    return None
