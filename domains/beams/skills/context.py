"""What a skill runs with: the world, the task, a seeded random generator, settings.

``SkillContext`` also answers the questions every skill asks of the task model:
the gripper pose of a fine location, the thing a grasped part belongs to, the
pose an object should have at a location, and how far it is from it. Poses are
world-frame (metres); object poses are those of the things' own frames, as in
``LocationGraph.object_poses``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.model.assembly import Connection, FitKind
from joinery.domains.beams.planning.locations import Location, LocationKind
from joinery.domains.beams.skills.settings import SkillSettings
from joinery.errors import SkillError
from joinery.se3 import Pose, pose_error
from joinery.skills.api import Skill, SkillCall, SkillOutcome, drive
from joinery.skills.sim.settings import SimSettings

if TYPE_CHECKING:
    from joinery.domains.beams.planning.task import BeamTask


@dataclass
class SkillContext:
    """The world a skill acts in, the task it serves, randomness and settings."""

    world: SimWorld
    task: BeamTask
    rng: np.random.Generator
    settings: SkillSettings = field(default_factory=SkillSettings)
    belief: Mapping[str, Pose] | None = None
    """Where the cell's observer believes each beam and peg is (kept up to date by it); None:
    skills find things where the simulation has them."""

    @staticmethod
    def create(task: BeamTask, seed: int = 0, sim: SimSettings = SimSettings(),
               settings: SkillSettings = SkillSettings()) -> SkillContext:
        """Build the world for ``task`` and ``seed`` and a generator seeded from it."""
        return SkillContext(SimWorld(task, sim, seed), task, np.random.default_rng([seed, 1]), settings)

    def run(self, skill: Skill, call: SkillCall, max_time: float | None = None) -> SkillOutcome:
        """Drive a skill to its end, stepping the world after every yield (tests, scripts).

        The executive does not use this: it steps the world itself between ticks.
        A skill still running after ``max_time`` simulated seconds (default: twice
        the skill timeout) fails.
        """
        return drive(skill, self, call, self.world, 2 * self.settings.timeout if max_time is None else max_time)

    @property
    def dt(self) -> float:
        """One control period (s): the time between two yields of a skill."""
        return self.world.dt

    # -- locations ------------------------------------------------------------
    def location(self, name: str) -> Location:
        try:
            return self.task.graph.by_name[name]
        except KeyError:
            raise SkillError(f"no location {name} in the location graph of {self.task.name}") from None

    def location_pose(self, name: str) -> Pose:
        """Gripper pose at a fine location (world frame, z down)."""
        return self.location(name).pose

    def location_of(self, thing: str, kind: LocationKind) -> str:
        name = self.task.graph.of(thing, kind)
        if name is None:
            raise SkillError(f"{thing} has no {kind.value} location in {self.task.name}")
        return name

    # -- things ---------------------------------------------------------------
    def thing_of(self, part: str) -> str:
        """The beam a grasp link belongs to, or the peg itself."""
        for beam, link in self.task.graph.grasp_links.items():
            if link == part:
                return beam
        if part in self.task.assembly.pegs:
            return part
        raise SkillError(f"{part} is neither a grasp link nor a peg of {self.task.name}")

    def beam_of_joint(self, joint: str) -> str:
        try:
            return self.task.assembly.beam_of_joint(joint)
        except KeyError as exc:
            raise SkillError(str(exc.args[0])) from None

    def is_peg(self, thing: str) -> bool:
        return thing in self.task.assembly.pegs

    def z_sign(self, thing: str) -> int:
        return self.task.geometry.placements[thing].z_sign if not self.is_peg(thing) else 1

    # -- poses ----------------------------------------------------------------
    def nominal_grasp(self, thing: str) -> Pose:
        """The gripper's pose in the thing's frame for the planned grasp."""
        graph = self.task.graph
        location = self.location_of(thing, LocationKind.TARGET if not self.is_peg(thing) else LocationKind.INPUT)
        return graph.object_poses[(thing, location)].inverse() @ graph.by_name[location].pose

    def object_pose_at(self, thing: str, location: str) -> Pose:
        """Pose the thing's frame has when it rests (or is held) at ``location``."""
        graph = self.task.graph
        pose = graph.object_poses.get((thing, location))
        if pose is None:
            return self.location_pose(location) @ self.nominal_grasp(thing).inverse()
        return pose

    def target_pose(self, thing: str) -> Pose:
        """Pose of the thing in the finished assembly."""
        return self.object_pose_at(thing, self.location_of(thing, LocationKind.TARGET))

    def pose_error(self, thing: str, target: Pose | None = None) -> tuple[float, float]:
        """Position (m) and angle (rad) error of the thing against ``target`` (default: its target)."""
        return pose_error(self.world.pose(thing), self.target_pose(thing) if target is None else target)

    def seen_pose(self, thing: str) -> Pose:
        """Where the observer believes ``thing`` is (``belief``), else the simulation's pose."""
        return self.belief[thing] if self.belief is not None else self.world.pose(thing)

    def within_tolerance(self, thing: str, target: Pose | None = None) -> bool:
        return self.settings.placed(*self.pose_error(thing, target))

    def assembled(self) -> frozenset[str]:
        """Beams the world holds in the assembly (seated, or the base)."""
        return self.world.seated

    def seats(self, beam: str) -> tuple[list[Connection], list[Connection]]:
        """Connections of ``beam`` to assembled beams: fits (into) and threads (through)."""
        assembled = self.assembled()
        seats: list[Connection] = []
        threads: list[Connection] = []
        for c in self.task.assembly.connections_of(beam):
            if c.beam_of_other_side(beam) in assembled:
                (threads if c.kind is FitKind.THROUGH else seats).append(c)
        return seats, threads
