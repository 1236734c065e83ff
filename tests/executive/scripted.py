"""A scripted world and scripted skills for tick-by-tick tests of the executive.

The world's physics is the planner's own fine transition model: every scripted
skill applies its action to the world's fine state after a few control periods,
and the world turns that state back into poses. Failures and faults are scripted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from joinery.domains.beams.model.assembly import ROBOT
from joinery.domains.beams.planning.fluents import misaligned, misaligned_beams
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.robot.fluents import held_part, loc_f, location_of, moved_f
from joinery.hookspecs import hookimpl
from joinery.planners.result import Action
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, SkillOutcome

PERIOD = 0.1


class ScriptedWorld:
    """Poses derived from a fine state; ``time`` advances by ``PERIOD`` per step."""

    def __init__(self, task: BeamTask):
        self.task = task
        self.state = task.fine_initial()
        self.time = 0.0
        self.steps = 0

    def step(self) -> None:
        self.time = round(self.time + PERIOD, 6)
        self.steps += 1

    def _location(self, thing: str) -> str:
        where = location_of(self.state, thing)
        if where is None:
            raise KeyError(f"{thing} is nowhere in the scripted world")
        return where

    def pose(self, thing: str) -> Pose:
        graph = self.task.graph
        where = self._location(thing)
        if where.startswith("near_"):
            target = graph.object_poses[(thing, where.removeprefix("near_"))]
            return target.shifted(np.array([0.02, 0.0, 0.0]))
        if (thing, where) in graph.object_poses:
            return graph.object_poses[(thing, where)]
        return graph.by_name[where].pose  # on a table spot or in the hand

    def gripper_pose(self) -> Pose:
        return self.task.graph.by_name[self._location(ROBOT)].pose

    def held(self) -> str | None:
        part = held_part(self.state, ROBOT)
        return None if part is None else self.task.fine_system.part_of[part]

    def apply(self, call: SkillCall) -> None:
        """The action's effect, except that inserting a beam knocks nothing (unlike the model)."""
        before = misaligned_beams(self.state)
        self.state = self.task.fine_system.apply(self.state, Action(0, call.name, call.args))
        for beam in misaligned_beams(self.state) - before:
            target = self.task.graph.of(beam, LocationKind.TARGET)
            knocked = {misaligned(beam), loc_f(beam, f"near_{target}")}
            self.state = frozenset(f for f in self.state if f not in knocked) | {loc_f(beam, target)}

    def knock(self, beam: str) -> None:
        target = self.task.graph.of(beam, LocationKind.TARGET)
        self.state = frozenset(moved_f(self.state, beam, f"near_{target}") | {misaligned(beam)})

    def capture(self, width: int, height: int) -> np.ndarray:
        return np.zeros((height, width, 3), np.uint8)

    def close(self) -> None:
        pass


@dataclass
class ScriptedSkill:
    """Applies its action after ``periods`` control periods; fails the first ``fail`` times."""

    name: str
    periods: int = 2
    fail: int = 0
    calls: list[SkillCall] = field(default_factory=list)

    def run(self, context, call: SkillCall):
        self.calls.append(call)
        for _ in range(self.periods):
            yield
        if self.fail > 0:
            self.fail -= 1
            return SkillOutcome(False, f"scripted failure {len(self.calls)}")  # never twice alike: not deterministic
        context.world.apply(call)
        return SkillOutcome(True, "done")


FINE_ACTIONS = ("move_f", "move_local", "pick_up_f", "putdown_f", "assemble_f_square", "assemble_f_cap",
                "assemble_f_through", "assemble_f_rotate", "fasten", "push")


class ScriptedPlugin:
    """A plugin registering one scripted skill per fine action."""

    def __init__(self, **fail: int):
        self.skills = {n: ScriptedSkill(n, fail=fail.get(n, 0)) for n in FINE_ACTIONS}

    @hookimpl
    def joinery_register_skills(self, register):
        for skill in self.skills.values():
            register(skill)
