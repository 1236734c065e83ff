"""Tool Tidy behind the planners' ``TaskDomain`` interface, for a workbench as observed.

The coarse and fine layers are the general robot domain (``domains/robot/coarse.lp``,
``domains/robot/fine.lp``, with ``domains/core/incremental.lp``) plus this package's
``coarse.lp`` and ``fine.lp``; the abstract layer is ``abstract.lp``. A ``TidyPlanning``
is made for one observation (``model.TidyModel``): unexplored, its only goal is
``perceived(workbench)`` and its plan perceives; once the workbench is observed, the
tools enter as facts (``tool/1``, their pockets) and fluents (``loc``/``loc_f`` where
they were seen, ``uncertain``), and the goals are the task file's classes matched to
the observed tools (``TidyModel.stow_goals``, ``handover_goals``).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from joinery.domains import INCREMENTAL, ROBOT_COARSE, ROBOT_FINE
from joinery.domains.robot.fluents import loc_f, location_of
from joinery.planners.problem import Problem
from joinery.planners.result import Action, Fluent, State, Term

from .fluents import ABSTRACT_FLUENTS, handed, perceived, seen, stowed, uncertain
from .model import BOARD, HOME, PERSON, PLACES, ROBOT, WORKBENCH, TidyModel
from .transitions import AbstractSystem, CoarseSystem, FineSystem

HERE = Path(__file__).resolve().parent
ABSTRACT = (INCREMENTAL, HERE / "abstract.lp")
COARSE = (*ROBOT_COARSE, HERE / "coarse.lp")
FINE = (*ROBOT_FINE, HERE / "fine.lp")
FINE_STEPS = 6
"""Longest fine refinement of one coarse action (perceive: look, move, look, move, look)."""
COARSE_PER_TOOL = 5
"""Coarse actions one tool may need: identify, move there, pick up, move on, stow or hand over."""


@dataclass(frozen=True)
class TidyPlanning:
    """The layer problems and transition systems of one task for one observation."""

    model: TidyModel

    @property
    def name(self) -> str:
        return f"{self.model.settings.name}:{'observed' if self.model.explored else 'unexplored'}"

    # -- facts ----------------------------------------------------------------
    def _goal_facts(self) -> tuple[Term, ...]:
        m = self.model
        return (*(("stow_goal", t) for t in m.stow_goals), *(("handover_goal", t) for t in m.handover_goals))

    @cached_property
    def _roles(self) -> tuple[Term, ...]:
        return (("robot", ROBOT), ("bench_place", WORKBENCH), ("board_place", BOARD), ("handover_place", PERSON))

    @cached_property
    def _coarse_facts(self) -> tuple[Term, ...]:
        m = self.model
        facts: list[Term] = [*self._roles, *(("place", p) for p in PLACES)]
        facts += [("next_to", a, b) for i, a in enumerate(PLACES) for b in PLACES[i + 1:]]
        facts += [("tool", t.name) for t in m.tools]
        facts += [("own_pocket", t, q) for t, q in sorted(m.own_pocket.items())]
        return tuple(facts)

    def _fine_facts(self, only: frozenset[str] | None) -> tuple[Term, ...]:
        m = self.model
        facts: list[Term] = [*self._roles, ("handover_at", "handover")]
        for t in m.tools:
            facts += [("tool", t.name), ("part_of", t.name, t.name)]
        facts += [("above", m.above(t.name), m.at(t.name)) for t in m.on_bench]
        facts += [("own_pocket", t, q) for t, q in sorted(m.own_pocket.items())]
        facts += [("pocket_at", p.name, m.target(p.name)) for p in m.pockets]
        facts += [("pocket_above", p.name, m.above(p.name)) for p in m.pockets]
        facts += [("view", v, WORKBENCH) for v in m.views]
        for location in m.locations.values():
            facts += [("location", location.name), ("in_area", location.name, location.area)]
        facts += [("next_to_f", a, b) for a, b in m.edges(only)]
        return tuple(facts)

    # -- abstract -------------------------------------------------------------
    def abstract_problem(self, state: State) -> Problem:
        """What is left of the goal, one abstract action per step."""
        m = self.model
        initial = frozenset(f for f in state if f[0] in ABSTRACT_FLUENTS)
        n = len(set(self.abstract_goal()) - initial)
        facts = (*self._roles, *self._goal_facts(), *(("unseen", u) for u in m.unseen))
        return Problem("abstract", ABSTRACT, facts, initial, self.abstract_goal(), n, n)

    def abstract_goal(self) -> tuple[Fluent, ...]:
        m = self.model
        return (perceived(WORKBENCH), *(stowed(t) for t in m.stow_goals), *(handed(t) for t in m.handover_goals))

    def unsolvable_reason(self, state: State, deadline: float | None, cancel: threading.Event | None = None) -> str:
        m = self.model
        seen_classes = ", ".join(f"{t.name} ({t.object_class})" for t in m.tools) or "none"
        if m.unseen:
            wanted = ", ".join(u.removeprefix("unseen_").rsplit("_", 1)[0] for u in m.unseen)
            return (f"the task asks for tools the workbench as observed does not hold (or has no pocket for): "
                    f"{wanted}; observed tools: {seen_classes}")
        return f"no sequence of perceive, stow and hand_over reaches the goal (observed tools: {seen_classes})"

    def subgoals(self, abstract: tuple[Action, ...], state: State) -> list[tuple[Fluent, ...]]:
        """One coarse goal per abstract action: its one fluent."""
        make = {"perceive": perceived, "stow": stowed, "hand_over": handed}
        return [(make[a.name](a.args[0]),) for a in abstract]

    def full_goal(self) -> tuple[Fluent, ...]:
        return self.abstract_goal()

    # -- coarse ---------------------------------------------------------------
    def coarse_initial(self) -> State:
        return self.fine_system.project(self.fine_initial())

    def coarse_problem(self, state: State, goal: tuple[Fluent, ...], label: str) -> Problem:
        pending = sum(1 for g in goal if g not in state and g[0] != "perceived")
        return Problem(label, COARSE, self._coarse_facts, state, goal, 0, COARSE_PER_TOOL * pending + 2)

    # -- fine -----------------------------------------------------------------
    def fine_initial(self) -> State:
        """The robot at home; once observed, every view seen and each tool where it was seen."""
        m = self.model
        state: set[Fluent] = {loc_f(ROBOT, HOME)}
        if m.explored:
            state |= {seen(v) for v in m.views}
            state |= {loc_f(t.name, m.at(t.name)) for t in m.on_bench}
            state |= {uncertain(t.name) for t in m.on_bench if t.uncertain}
            for t in m.tools:
                if t.done == "stowed" and t.name in m.own_pocket:
                    state |= {stowed(t.name), loc_f(t.name, m.target(m.own_pocket[t.name]))}
                elif t.done == "handed":
                    state |= {handed(t.name), loc_f(t.name, "handover")}
        return frozenset(state)

    def fine_problem(self, state: State, before: State, action: Action, after: State, prune: bool) -> Problem:
        """With ``prune``, only the moves near the tools the action names, the robot carries or the robot is
        at, and out of the pocket the robot is over."""
        m = self.model
        here = location_of(state, ROBOT)
        only = {a for a in action.args if a in m.tool_names} | {f[2] for f in before if f[0] == "in_hand"}
        only |= {t for t in m.tool_names if here in m.near(t)}
        pocket = m.pocket_of(here or "")
        if pocket is not None:  # the robot is over a pocket whose tool may be forgotten: its way out
            only.add(pocket)
        starts = tuple(("start", f) for f in sorted(before))
        facts = self._fine_facts(frozenset(only) if prune else None) + starts
        return Problem(f"fine {action}", FINE, facts, state, tuple(sorted(after)), 1, FINE_STEPS)

    # -- validation -----------------------------------------------------------
    @cached_property
    def abstract_system(self) -> AbstractSystem:
        return AbstractSystem(self.model)

    @cached_property
    def coarse_system(self) -> CoarseSystem:
        return CoarseSystem(self.model)

    @cached_property
    def fine_system(self) -> FineSystem:
        return FineSystem(self.model)


__all__ = ["ABSTRACT", "COARSE", "FINE", "TidyPlanning"]
