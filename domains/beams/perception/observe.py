"""What the world shows, in the planner's vocabulary, and where it differs from the plan.

Poses are compared with the targets geometrically: a beam within tolerance of its
target is in place, a beam in the assembly area but off its target is misaligned
(and lies near its target), a peg at its hole is fastened; the gripper is at the
location whose pose it is closest to, or near it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.model.assembly import ROBOT
from joinery.domains.beams.planning.fluents import (
    fastened_f_of,
    in_assembly,
    is_fastened_f,
    is_misaligned,
    misaligned,
    things_in_assembly,
)
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.skills.settings import SkillSettings
from joinery.domains.robot.fluents import held_part, in_hand_f, is_in_hand_f, loc_f, location_of, locations, things_at
from joinery.planners.pipeline import Start
from joinery.planners.result import Fluent, State
from joinery.se3 import Pose, pose_error

NEAR_RADIUS = 0.06
"""A thing within this distance (m) of a location, but not at it, is near it."""
HOLE_LATERAL = 0.004
"""A peg this close (m) to its hole's axis, at its depth, is in the hole (its estimate's error
reaches 2 mm; a peg beside its hole is at least a peg radius off and 20 mm higher)."""
HOLE_HEIGHT = 0.006
ROBOT_TOLERANCE = 0.01
"""The gripper closer than this (m) to a location's pose is at the location."""


@dataclass(frozen=True)
class PoseError:
    """Distance (m) and rotation (rad) between two poses."""

    distance: float
    angle: float

    @staticmethod
    def between(a: Pose, b: Pose) -> PoseError:
        return PoseError(*pose_error(a, b))


def _peg_error(pose: Pose, target: Pose) -> PoseError:
    """Pegs are symmetric about their axis: compare positions only."""
    return PoseError(float(np.linalg.norm(pose.position - target.position)), 0.0)


class Observer:
    """Turns world poses into the fine state the planner reasons about."""

    def __init__(self, task: BeamTask, settings: SkillSettings = SkillSettings()):
        self.task = task
        self.settings = settings
        graph = task.graph
        self.targets = {t: graph.object_poses[(t, graph.owned(t, LocationKind.TARGET))]
                        for t in (*task.assembly.components, *task.assembly.pegs)}
        self.inputs = {t: graph.object_poses[(t, graph.owned(t, LocationKind.INPUT))]
                       for t in (*task.assembly.movable, *task.assembly.pegs)}
        self.pegs = frozenset(task.assembly.pegs)

    def placed(self, error: PoseError) -> bool:
        """Close enough to count as placed (the skills' own rule, ``SkillSettings.placed``)."""
        return self.settings.placed(error.distance, error.angle)

    def error(self, thing: str, pose: Pose) -> PoseError:
        target = self.targets[thing]
        return _peg_error(pose, target) if thing in self.pegs else PoseError.between(pose, target)

    def in_hole(self, peg: str, pose: Pose) -> bool:
        """A peg within ``HOLE_LATERAL`` of its hole's axis and ``HOLE_HEIGHT`` of its depth: one
        beside its hole stands on the beams, a profile (20 mm) higher."""
        offset = pose.position - self.targets[peg].position
        return float(np.linalg.norm(offset[:2])) <= HOLE_LATERAL and abs(float(offset[2])) <= HOLE_HEIGHT

    def robot_location(self, gripper: Pose) -> str:
        best = min(self.task.graph.locations,
                   key=lambda loc: (loc.kind is LocationKind.NEAR,
                                    float(np.linalg.norm(loc.pose.position - gripper.position))))
        distance = float(np.linalg.norm(best.pose.position - gripper.position))
        if distance <= ROBOT_TOLERANCE or best.kind is LocationKind.ABOVE:
            return best.name
        near = f"near_{best.name}"
        return near if near in self.task.graph.by_name else best.name

    def observe(self, poses: dict[str, Pose], gripper: Pose, held: str | None) -> Start:
        """The fine state shown by the world, and its coarse projection."""
        task, graph = self.task, self.task.graph
        here = self.robot_location(gripper)
        base = task.assembly.base
        fine: set[Fluent] = {loc_f(ROBOT, here), in_assembly(base),
                             loc_f(base, graph.owned(base, LocationKind.TARGET))}
        if held is not None:
            part = held if held in self.pegs else graph.grasp_links[held]
            fine |= {in_hand_f(ROBOT, part), loc_f(held, here)}
            if held not in self.pegs and self.placed(self.error(held, poses[held])):
                fine.add(in_assembly(held))  # inserted, not yet let go
        for beam in task.assembly.movable:
            if beam != held:
                fine |= self._beam(beam, poses[beam])
        for peg in sorted(self.pegs):
            connection = task.assembly.connection_of_peg(peg)
            if peg == held:
                continue
            at_hole = self.in_hole(peg, poses[peg])
            if at_hole and set(connection.beams) <= things_in_assembly(fine):
                fine |= {in_assembly(peg), fastened_f_of(connection),
                         loc_f(peg, graph.owned(peg, LocationKind.TARGET))}
            else:
                fine.add(loc_f(peg, self._resting_place(peg, poses[peg])))
        state = frozenset(fine)
        return Start(task.fine_system.project(state), state)

    def _beam(self, beam: str, pose: Pose) -> set[Fluent]:
        graph = self.task.graph
        target = graph.owned(beam, LocationKind.TARGET)
        error = self.error(beam, pose)
        if self.placed(error):
            return {in_assembly(beam), loc_f(beam, target)}
        if error.distance <= NEAR_RADIUS:
            return {in_assembly(beam), misaligned(beam), loc_f(beam, f"near_{target}")}
        return {loc_f(beam, self._resting_place(beam, pose))}

    def _resting_place(self, thing: str, pose: Pose) -> str:
        """Its own input location, or the table spot it lies closest to."""
        if PoseError.between(pose, self.inputs[thing]).distance <= NEAR_RADIUS:
            return self.task.graph.owned(thing, LocationKind.INPUT)
        spots = [loc for loc in self.task.graph.locations if loc.kind is LocationKind.TABLE]
        return min(spots, key=lambda loc: float(np.linalg.norm(loc.pose.position[:2] - pose.position[:2]))).name


def mismatches(expected: State, observed: State) -> list[str]:
    """Facts the plan expects that the world does not show (ignoring where the robot is,
    and with it what it carries, and misalignment the plan predicted but that did not happen)."""
    here = location_of(observed, ROBOT)
    carried = things_at(observed, here) if here is not None and held_part(observed, ROBOT) is not None else set()
    moving = carried | {ROBOT}
    ignored = {f for f in expected if is_misaligned(f)}
    ignored |= {loc_f(thing, where) for thing, where in locations(expected)
                if thing in moving or where.startswith("near_")}
    problems = [f"expected {fluent}" for fluent in sorted(expected - observed - ignored)]
    problems += [f"unexpected {fluent}" for fluent in sorted(observed - expected)
                 if is_misaligned(fluent) or is_in_hand_f(fluent) or is_fastened_f(fluent)]
    return problems
