"""The beam task behind the planners' ``TaskDomain`` interface."""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from joinery.domains import INCREMENTAL, ROBOT_COARSE, ROBOT_FINE
from joinery.domains.beams.model.assembly import ROBOT, Assembly
from joinery.domains.beams.model.geometry import AssemblyGeometry, solve_geometry
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset
from joinery.domains.beams.planning import facts
from joinery.domains.robot.fluents import held_things, location_of
from joinery.planners import solver
from joinery.planners.problem import Problem
from joinery.planners.result import Action, Fluent, PlanStatus, State, Term

from .bounds import coarse_lower_bound, coarse_upper_bound, fine_lower_bound
from .fluents import in_assembly, things_in_assembly
from .locations import AREAS, Layout, LocationGraph, build_location_graph
from .transitions import AbstractSystem, CoarseSystem, FineSystem
from .zoom import relevant_places, relevant_things, restrict, zoom_locations

log = logging.getLogger(__name__)

HERE = Path(__file__).resolve().parent
ABSTRACT = (INCREMENTAL, HERE / "sequencing.lp", HERE / "abstract.lp")
DIAGNOSIS = ABSTRACT + (HERE / "abstract_diagnosis.lp",)
COARSE = (*ROBOT_COARSE, HERE / "sequencing.lp", HERE / "coarse.lp")
FINE_MOTION = (*ROBOT_FINE, HERE / "fine_bridge.lp")
FINE_TASK = FINE_MOTION + (HERE / "sequencing.lp", HERE / "fine.lp")
TASK_ACTIONS = frozenset({"assemble", "fasten", "push"})
"""Coarse actions whose fine refinement needs the task's assembly actions."""
FINE_SLACK = 8
"""Fine plans longer than the lower bound plus this are reported as impossible."""


@dataclass(frozen=True)
class BeamTask:
    """One assembly to plan: model, geometry, location graph and the layer problems."""

    assembly: Assembly
    geometry: AssemblyGeometry
    graph: LocationGraph

    @staticmethod
    def load(assembly_path: str | Path, beamset_path: str | Path, layout: Layout | None = None) -> BeamTask:
        assembly = load_assembly(assembly_path, load_beamset(beamset_path))
        geometry = solve_geometry(assembly)
        return BeamTask(assembly, geometry, build_location_graph(assembly, geometry, layout))

    @property
    def name(self) -> str:
        return self.assembly.name

    @cached_property
    def needs_rotation(self) -> frozenset[str]:
        return frozenset(self.geometry.prerotations)

    # -- abstract -------------------------------------------------------------
    def abstract_problem(self, state: State) -> Problem:
        """The beams not yet in, one per step, from the beams ``state`` has in the assembly."""
        placed = things_in_assembly(state) & set(self.assembly.components)
        n = len(self.assembly.components) - len(placed | {self.assembly.base})
        return Problem("abstract", ABSTRACT, tuple(facts.sequencing_facts(self.assembly)),
                       frozenset(in_assembly(b) for b in placed), (), n, n)

    def unsolvable_reason(self, state: State, deadline: float | None, cancel: threading.Event | None = None) -> str:
        """Name the beams no sequence can place (the most that can be placed, and the rest)."""
        base = self.abstract_problem(state)
        problem = Problem("abstract diagnosis", DIAGNOSIS, base.facts + (("idle_allowed",),), base.initial, (),
                          base.lower, base.upper)
        outcome = solver.optimise(problem, base.upper, (), "diagnose", deadline, cancel=cancel)
        if outcome.status is not PlanStatus.SOLVED:
            return f"no assembly sequence exists for {self.name}"
        placed = things_in_assembly(outcome.final)
        missing = [b for b in self.assembly.movable if b not in placed]
        return (f"no assembly sequence exists for {self.name}: beams that cannot be placed: "
                f"{', '.join(missing)}")

    def subgoals(self, abstract: tuple[Action, ...], state: State) -> list[tuple[Fluent, ...]]:
        return facts.subgoals(self.assembly, [a.args[0] for a in abstract], state)

    def full_goal(self) -> tuple[Fluent, ...]:
        return facts.full_goal(self.assembly)

    def abstract_goal(self) -> tuple[Fluent, ...]:
        """Every beam of the assembly in it."""
        return tuple(in_assembly(b) for b in self.assembly.components)

    # -- coarse ---------------------------------------------------------------
    @cached_property
    def _coarse_facts(self) -> tuple[Term, ...]:
        return tuple(facts.coarse_facts(self.assembly))

    def coarse_initial(self) -> State:
        return facts.coarse_initial_state(self.assembly)

    def coarse_problem(self, state: State, goal: tuple[Fluent, ...], label: str) -> Problem:
        """Only the robot, the goal's things and the assembled beams take part (others are never touched)."""
        items = {a for g in goal for a in g[1:]}
        assembled = things_in_assembly(state) & set(self.assembly.components)
        initial = restrict(state, items | assembled | held_things(state) | {ROBOT} | set(AREAS))
        return Problem(label, COARSE, self._coarse_facts, initial, goal,
                       coarse_lower_bound(self.assembly, state, goal), coarse_upper_bound(self.assembly, state, goal))

    # -- fine -----------------------------------------------------------------
    def fine_initial(self) -> State:
        return facts.fine_initial_state(self.assembly, self.graph)

    def fine_problem(self, state: State, before: State, action: Action, after: State, prune: bool) -> Problem:
        """The zoomed fine problem whose plans implement ``before --action--> after``."""
        things = relevant_things(self.assembly, before, action, after)
        places = relevant_places(before, after)
        robot_at = location_of(state, ROBOT)
        if robot_at is None:
            raise ValueError(f"{ROBOT} is nowhere in the fine state of {self.name}")
        locations = zoom_locations(self.graph, places, things, robot_at, prune)
        names = things | {ROBOT} | locations | places | self._parts(things)
        initial = restrict(state, names)
        start = restrict(before, names)
        goal = tuple(sorted(restrict(after, names)))
        task = action.name in TASK_ACTIONS
        problem_facts = (facts.fine_static_facts(self.assembly, sorted(things), self.needs_rotation, task)
                         + facts.fine_object_facts(self.assembly, self.graph, sorted(things), locations)
                         + [("start", f) for f in sorted(start)])
        lower = fine_lower_bound(self.graph, locations, initial, action)
        return Problem(f"fine {action}", FINE_TASK if task else FINE_MOTION, tuple(problem_facts), initial, goal,
                       lower, lower + FINE_SLACK)

    def _parts(self, things: set[str]) -> set[str]:
        """Names of the links and joints of the beams among ``things``."""
        return {p.name for b in things if b in self.assembly.components for p in self.assembly.beam(b).parts}

    # -- validation -----------------------------------------------------------
    @cached_property
    def abstract_system(self) -> AbstractSystem:
        return AbstractSystem(self.assembly)

    @cached_property
    def coarse_system(self) -> CoarseSystem:
        return CoarseSystem(self.assembly)

    @cached_property
    def fine_system(self) -> FineSystem:
        return FineSystem(self.assembly, self.graph, self.needs_rotation)
