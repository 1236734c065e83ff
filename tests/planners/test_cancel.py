"""Stopping planning from outside: a cancel event ends a running clingo solve, and huge
time limits mean no limit. Solved for real; the bounds on waiting only guard against a hang."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import pytest

from joinery.domains.beams.model.ladder import write_ladder
from joinery.domains.beams.planning.task import BeamTask
from joinery.planners import solver
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.problem import Problem
from joinery.planners.result import PlanStatus
from joinery.planners.validate import replay
from tests.planners._instances import planned

PIGEONHOLE = Problem("pigeonhole", (Path(__file__).with_name("pigeonhole.lp"),), (), frozenset(), (), 0, 0)
"""One horizon whose solve runs far longer than any test waits."""
HANG_GUARD_S = 30.0
T = TypeVar("T")


def cancelled_after(delay: float, call: Callable[[threading.Event], T]) -> T:
    """Run ``call(event)`` in a worker thread (as the executive does), set the event after
    ``delay`` seconds and return what the call returned; fail if it does not return."""
    cancel, returned = threading.Event(), []
    worker = threading.Thread(target=lambda: returned.append(call(cancel)), daemon=True)
    worker.start()
    time.sleep(delay)
    cancel.set()
    worker.join(HANG_GUARD_S)
    assert not worker.is_alive(), f"planning did not stop within {HANG_GUARD_S} s of the cancel event"
    return returned[0]


def test_cancel_interrupts_a_running_solve():
    outcome = cancelled_after(0.3, lambda cancel: solver.plan(PIGEONHOLE, cancel=cancel))
    assert outcome.status is PlanStatus.CANCELLED


def test_cancel_interrupts_optimisation():
    outcome = cancelled_after(0.3, lambda cancel: solver.optimise(PIGEONHOLE, 0, (), "query", cancel=cancel))
    assert outcome.status is PlanStatus.CANCELLED


def test_deadline_interrupts_a_running_solve():
    outcome = solver.plan(PIGEONHOLE, time.monotonic() + 0.3)
    assert outcome.status is PlanStatus.TIMEOUT


def test_cancel_wins_over_an_unreached_deadline():
    outcome = cancelled_after(0.3, lambda cancel: solver.plan(PIGEONHOLE, time.monotonic() + 1e10, cancel=cancel))
    assert outcome.status is PlanStatus.CANCELLED


@pytest.fixture(scope="module")
def ladder(tmp_path_factory: pytest.TempPathFactory) -> BeamTask:
    """Four rungs: at two layers one coarse solve for the whole ladder, far too hard to finish."""
    return BeamTask.load(*write_ladder(4, tmp_path_factory.mktemp("ladder")))


def test_cancel_stops_a_hard_coarse_solve(ladder):
    result = cancelled_after(1.0, lambda cancel: plan_task(ladder, PlanOptions(layers=2), cancel=cancel))
    assert result.status is PlanStatus.CANCELLED
    assert result.reason is not None and result.reason.endswith(": cancelled")
    assert result.reason.startswith("coarse layer, subgoal 1 of 1")
    assert (result.abstract, result.coarse, result.fine) == ((), (), ())
    assert result.as_dict()["status"] == "cancelled"


def test_cancel_stops_three_layers_with_the_plans_so_far(tmp_path):
    task = BeamTask.load(*write_ladder(30, tmp_path))  # hundreds of subproblems, seconds in all
    result = cancelled_after(0.5, lambda cancel: plan_task(task, cancel=cancel))
    assert result.status is PlanStatus.CANCELLED
    assert result.reason is not None and result.reason.endswith("cancelled")
    # what was planned before the stop is a valid prefix
    replay(task.abstract_system, task.coarse_initial(), result.abstract, "abstract")
    replay(task.coarse_system, task.coarse_initial(), result.coarse, "coarse")
    replay(task.fine_system, task.fine_initial(), result.fine, "fine")


def test_event_set_before_the_call_cancels_at_once(data):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    cancel = threading.Event()
    cancel.set()
    result = plan_task(task, PlanOptions(), cancel=cancel)
    assert result.status is PlanStatus.CANCELLED
    assert result.reason == "cancelled before planning started"
    assert result.stats["horizons"] == 0
    assert (result.abstract, result.coarse, result.fine) == ((), (), ())
    assert solver.plan(task.abstract_problem(task.coarse_initial()), cancel=cancel).status is PlanStatus.CANCELLED


def test_unset_event_changes_nothing(data):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    result = plan_task(task, cancel=threading.Event())
    _, reference = planned(str(data / "d1.xml"), str(data / "ramp_beams.xml"))
    assert result.status is PlanStatus.SOLVED
    assert (result.abstract, result.coarse, result.fine) == (reference.abstract, reference.coarse, reference.fine)


@pytest.mark.parametrize("limit", [1e10, math.inf], ids=["1e10", "inf"])
def test_huge_time_limit_is_no_limit(data, limit):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    result = plan_task(task, PlanOptions(time_limit=limit))
    _, reference = planned(str(data / "d1.xml"), str(data / "ramp_beams.xml"))
    assert result.status is PlanStatus.SOLVED, result.reason
    assert (result.abstract, result.coarse, result.fine) == (reference.abstract, reference.coarse, reference.fine)


@pytest.mark.parametrize("ahead", [1e10, math.inf], ids=["1e10", "inf"])
def test_solver_waits_for_a_far_deadline(data, ahead):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    outcome = solver.plan(task.abstract_problem(task.coarse_initial()), time.monotonic() + ahead)
    assert outcome.status is PlanStatus.SOLVED
    assert len(outcome.actions) == len(task.assembly.movable)
