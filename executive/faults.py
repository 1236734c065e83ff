"""Fault injection: after a skill succeeds, perturb the world physically (seeded).

- ``fasten``: the peg is dropped instead of pinned and lands on the intermediate table;
- ``assemble_*``: another loose beam is knocked a few millimetres out of place;
- ``pick_up_f``: the part slips out of the gripper where it was picked.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.locations import LocationKind
from joinery.se3 import Pose
from joinery.domains.beams.task import BeamTask
from joinery.skills.api import SkillCall

log = logging.getLogger(__name__)

KNOCK_M = 0.008
"""How far a knocked beam is pushed out of place."""


@dataclass
class FaultInjector:
    """Per-skill fault probabilities; ``rng`` is the run's seeded generator."""

    probabilities: dict[str, float]
    rng: np.random.Generator

    def _chance(self, skill: str) -> bool:
        key = "assemble" if skill.startswith("assemble_f_") and "assemble" in self.probabilities else skill
        p = self.probabilities.get(key, 0.0)
        return p > 0 and float(self.rng.random()) < p

    def after(self, call: SkillCall, world, task: BeamTask) -> str | None:
        """Maybe perturb the world after ``call`` succeeded; return what was done."""
        if not self._chance(call.name):
            return None
        if call.name == "fasten":
            peg = call.args[-1]
            world.unpin(peg)
            if world.held() == peg:
                world.release()
            spot = next(l for l in task.graph.locations if l.kind is LocationKind.TABLE)
            world.set_pose(peg, Pose.translation_only(spot.pose.position[0], spot.pose.position[1], 0.0))  # upright
            return f"{peg} dropped onto {spot.name}"
        if call.name.startswith("assemble_f_"):
            joint = call.args[-1]
            beam = next(b.name for b in task.assembly.beams if any(j.name == joint for j in b.joints))
            loose = [b for b in world.seated_beams() if b != beam and b != task.assembly.base and not world.is_pinned(b)]
            if not loose:
                return None
            victim = loose[int(self.rng.integers(len(loose)))]
            world.unseat(victim)
            angle = float(self.rng.uniform(0, 2 * np.pi))
            world.set_pose(victim, world.pose(victim).shifted(KNOCK_M * np.array([np.cos(angle), np.sin(angle), 0.0])))
            return f"{victim} knocked {KNOCK_M * 1000:.0f} mm out of place"
        if call.name == "pick_up_f" and world.held() is not None:
            thing = world.held()
            world.release()
            return f"{thing} slipped out of the gripper"
        return None
