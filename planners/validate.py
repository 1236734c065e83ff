"""Independent replay of plans through the task's Python transition systems.

A plan that fails replay is a bug in a domain program or in zooming, so it raises
``PlanValidationError`` naming the layer, the step and the reason.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from joinery.errors import PlanValidationError

from .domain import TaskDomain, TransitionSystem
from .result import Action, Fluent, PlanResult, State


def replay(system: TransitionSystem, initial: State, actions: Iterable[Action], layer: str) -> list[State]:
    """States visited by ``actions`` from ``initial`` (initial included)."""
    states = [initial]
    for action in actions:
        why = system.check(states[-1], action)
        if why is not None:
            raise PlanValidationError(f"{layer} plan, step {action.step} {action}: {why}")
        states.append(system.apply(states[-1], action))
    return states


def _require(state: State, goal: Sequence[Fluent], layer: str) -> None:
    missing = [g for g in goal if g not in state]
    if missing:
        raise PlanValidationError(f"{layer} plan does not reach its goal: missing {missing}")


def validate(domain: TaskDomain, result: PlanResult, coarse_start: State | None = None,
             fine_start: State | None = None) -> None:
    """Replay every layer from the start states (default: the task's initial ones);
    check that each fine segment projects onto its coarse transition."""
    coarse_start = domain.coarse_initial() if coarse_start is None else coarse_start
    fine_start = domain.fine_initial() if fine_start is None else fine_start
    goal = domain.full_goal()
    if result.abstract:
        start = domain.abstract_problem(coarse_start).initial
        _require(replay(domain.abstract_system, start, result.abstract, "abstract")[-1], domain.abstract_goal(),
                 "abstract")
    coarse = replay(domain.coarse_system, coarse_start, result.coarse, "coarse")
    _require(coarse[-1], goal, "coarse")
    fine = replay(domain.fine_system, fine_start, result.fine, "fine")
    project = domain.fine_system.project
    if len(result.refinements) != len(result.coarse):
        raise PlanValidationError(f"{len(result.coarse)} coarse actions but {len(result.refinements)} refinements")
    ends = [0] + [r.fine_end for r in result.refinements]
    for previous_end, r in zip(ends[:-1], result.refinements, strict=True):
        if r.fine_start != previous_end or r.fine_end < r.fine_start:
            raise PlanValidationError(f"the refinement of coarse step {r.coarse_index + 1} does not follow on "
                                      f"at fine step {previous_end + 1}")
    if ends[-1] != len(result.fine):
        raise PlanValidationError(f"the refinements cover {ends[-1]} fine steps, the fine plan has {len(result.fine)}")
    if project(fine[0]) != coarse[0]:
        raise PlanValidationError("the initial fine state does not refine the initial coarse state")
    for r in result.refinements:
        before, after = coarse[r.coarse_index], coarse[r.coarse_index + 1]
        action = result.coarse[r.coarse_index]
        for i in range(r.fine_start, r.fine_end):
            seen = project(fine[i + 1])
            if seen != after and (i + 1 < r.fine_end and seen != before):
                raise PlanValidationError(f"fine step {i + 1} {result.fine[i]} (refining {action}) leaves the "
                                          f"coarse transition: {sorted(seen ^ before)}")
        if project(fine[r.fine_end]) != after:
            raise PlanValidationError(f"fine steps {r.fine_start + 1}..{r.fine_end} do not implement {action}: "
                                      f"{sorted(project(fine[r.fine_end]) ^ after)}")
