"""Planning pipeline: abstract sequence → coarse plan per subgoal → fine plan per transition.

Three layers (default) feed the abstract sequence to the coarse layer as successive
subgoals; two layers (the REBA baseline) plan the whole goal at once at the coarse
resolution. Every result is validated by replay before it is returned.

Planning can be cancelled from another thread through a ``threading.Event``: it is
looked at before every subproblem and while the solver grounds and solves, and a set
event ends the call with ``PlanStatus.CANCELLED``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, replace
from typing import Annotated

from annotated_types import Gt, Interval

from . import solver
from .domain import TaskDomain
from .problem import Problem
from .result import Action, PlanResult, PlanStatus, Refinement, State
from .validate import validate

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PlanOptions:
    """How to plan: ``layers`` 3 or 2, location pruning, time limit in seconds (None or inf: none)."""

    layers: Annotated[int, Interval(ge=2, le=3)] = 3
    """3: abstract, coarse, fine; 2: the REBA baseline without the abstract layer."""
    prune: bool = True
    """The fine layer's location-pruning heuristic."""
    time_limit: Annotated[float, Gt(0)] | None = None
    """Seconds for the whole call (None or inf: no limit; 0, negative and NaN are refused)."""
    validate: bool = True
    """Replay every plan through the transition systems before returning it."""


def checked_time_limit(seconds: float | None) -> float | None:
    """A time limit as the planners take it: None (no limit) for None or inf, else the positive
    number of seconds; ``ValueError`` for 0, a negative number or NaN."""
    if seconds is None:
        return None
    if not seconds > 0:  # NaN too
        raise ValueError(f"time limit must be more than 0 seconds (None or inf: no limit), not {seconds}")
    return None if math.isinf(seconds) else seconds


def _renumber(actions: tuple[Action, ...], offset: int) -> list[Action]:
    return [Action(offset + i + 1, a.name, a.args) for i, a in enumerate(actions)]


@dataclass(frozen=True)
class Start:
    """Where planning starts: a coarse state and the fine state refining it."""

    coarse: State
    fine: State


_STOPPED = {PlanStatus.TIMEOUT: "time limit reached", PlanStatus.CANCELLED: "cancelled"}
"""How a failure reason ends when a layer was stopped rather than failed."""


def plan_task(domain: TaskDomain, options: PlanOptions = PlanOptions(), start: Start | None = None, *,
              cancel: threading.Event | None = None) -> PlanResult:
    """Plan every layer for ``domain`` from ``start`` (default: the task's initial state).

    Failures come back as a status with a reason. Setting ``cancel`` (from another
    thread) stops planning at the next opportunity, a running clingo solve included;
    the result is then CANCELLED with the plans of the layers finished so far.
    """
    if options.layers not in (2, 3):
        raise ValueError(f"layers must be 2 or 3, not {options.layers}")
    limit = checked_time_limit(options.time_limit)
    start = start or Start(domain.coarse_initial(), domain.fine_initial())
    started = time.monotonic()
    deadline = None if limit is None else started + limit
    seconds = {"abstract": 0.0, "coarse": 0.0, "fine": 0.0}
    stats = {"coarse_subproblems": 0, "fine_subproblems": 0, "horizons": 0}

    def failed(status: PlanStatus, reason: str, abstract: tuple[Action, ...] = (), coarse: tuple[Action, ...] = (),
               fine: tuple[Action, ...] = ()) -> PlanResult:
        seconds["total"] = time.monotonic() - started
        log.info("%s: %s: %s", domain.name, status.value, reason)
        return PlanResult(status, reason, abstract, coarse, fine, seconds=seconds, stats=stats)

    def cancelled() -> bool:
        return cancel is not None and cancel.is_set()

    if cancelled():
        return failed(PlanStatus.CANCELLED, "cancelled before planning started")
    abstract: tuple[Action, ...] = ()
    if options.layers == 3:
        outcome = solver.plan(domain.abstract_problem(start.coarse), deadline, cancel=cancel)
        seconds["abstract"] = outcome.seconds
        stats["horizons"] += outcome.horizons_tried
        if outcome.status in _STOPPED:
            return failed(outcome.status, f"{_STOPPED[outcome.status]} in the abstract layer")
        if outcome.status is PlanStatus.UNSATISFIABLE:
            reason = "" if cancelled() else domain.unsolvable_reason(start.coarse, deadline, cancel)
            if cancelled():  # before or during the diagnosis
                return failed(PlanStatus.CANCELLED, "cancelled in the abstract layer")
            return failed(PlanStatus.UNSATISFIABLE, reason)
        abstract = tuple(_renumber(outcome.actions, 0))
        goals = domain.subgoals(abstract, start.coarse)
        log.info("%s: abstract sequence %s in %.3f s", domain.name, " ".join(a.args[0] for a in abstract),
                 outcome.seconds)
    else:
        goals = [domain.full_goal()]

    coarse: list[Action] = []
    state = start.coarse
    for index, goal in enumerate(goals):
        problem = domain.coarse_problem(state, goal, f"coarse {index + 1}/{len(goals)}")
        outcome = solver.plan(problem, deadline, cancel=cancel)
        seconds["coarse"] += outcome.seconds
        stats["coarse_subproblems"] += 1
        stats["horizons"] += outcome.horizons_tried
        if outcome.status is not PlanStatus.SOLVED:
            what = _STOPPED.get(outcome.status, f"no plan within {problem.upper} steps")
            shown = ", ".join(f"{g[0]}({', '.join(g[1:])})" for g in goal[:3])
            more = f" and {len(goal) - 3} more" if len(goal) > 3 else ""
            return failed(outcome.status, f"coarse layer, subgoal {index + 1} of {len(goals)} ({shown}{more}): {what}",
                          abstract=abstract, coarse=tuple(coarse))
        coarse += _renumber(outcome.actions, len(coarse))
        state = (state - problem.initial) | outcome.final
    log.info("%s: coarse plan of %d steps in %.3f s", domain.name, len(coarse), seconds["coarse"])

    fine: list[Action] = []
    refinements: list[Refinement] = []
    fine_state = start.fine
    before: State = start.coarse
    solved: dict[Problem, solver.Outcome] = {}  # zoomed transitions recur (e.g. empty-handed moves)
    for index, action in enumerate(coarse):
        if cancelled():  # also between recurring transitions, which need no solver call
            return failed(PlanStatus.CANCELLED, f"fine layer, coarse step {action.step} {action}: cancelled",
                          abstract=abstract, coarse=tuple(coarse), fine=tuple(fine))
        after = domain.coarse_system.apply(before, action)
        problem = domain.fine_problem(fine_state, before, action, after, options.prune)
        known = solved.get(problem)
        outcome = known or solver.plan(problem, deadline, cancel=cancel)
        if known is None:
            solved[problem] = outcome
            seconds["fine"] += outcome.seconds
            stats["fine_subproblems"] += 1
            stats["horizons"] += outcome.horizons_tried
        if outcome.status is not PlanStatus.SOLVED:
            what = _STOPPED.get(outcome.status, "no fine implementation")
            return failed(outcome.status, f"fine layer, coarse step {action.step} {action}: {what}",
                          abstract=abstract, coarse=tuple(coarse), fine=tuple(fine))
        refinements.append(Refinement(index, len(fine), len(fine) + len(outcome.actions)))
        fine += _renumber(outcome.actions, len(fine))
        fine_state = (fine_state - problem.initial) | outcome.final
        before = after
    seconds["total"] = time.monotonic() - started
    log.info("%s: fine plan of %d steps in %.3f s", domain.name, len(fine), seconds["fine"])
    result = PlanResult(PlanStatus.SOLVED, None, abstract, tuple(coarse), tuple(fine), tuple(refinements),
                        seconds, stats)
    if options.validate:
        validate(domain, result, start.coarse, start.fine)
    return replace(result, seconds={**seconds, "total": time.monotonic() - started})
