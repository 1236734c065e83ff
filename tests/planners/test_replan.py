"""Planning from an observed state: what the executive does after a failure."""

from __future__ import annotations

import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.robot.fluents import in_hand_f, moved_f
from joinery.planners.pipeline import Start, plan_task
from joinery.planners.result import PlanStatus
from joinery.planners.validate import replay
from tests.conftest import DATA


@pytest.fixture(scope="module")
def d1() -> tuple[BeamTask, object]:
    task = BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml")
    return task, plan_task(task)


def _after(task: BeamTask, result, coarse_steps: int) -> Start:
    """The states reached after the first ``coarse_steps`` coarse actions."""
    end = result.refinements[coarse_steps - 1].fine_end
    fine = replay(task.fine_system, task.fine_initial(), result.fine[:end], "fine")[-1]
    return Start(task.fine_system.project(fine), fine)


def _edit(start: Start, task: BeamTask, drop=(), add=()) -> Start:
    fine = (start.fine - set(drop)) | set(add)
    return Start(task.fine_system.project(fine), fine)


def test_replanning_from_a_state_on_the_plan_finishes_the_same_plan(d1):
    task, result = d1
    start = _after(task, result, 12)  # b4 in and pegged
    again = plan_task(task, start=start)
    assert again.status is PlanStatus.SOLVED
    assert len(again.coarse) == len(result.coarse) - 12
    assert [a.args[0] for a in again.abstract] == [a.args[0] for a in result.abstract][1:]


def test_an_observed_misaligned_beam_is_pushed_before_the_next_insertion(d1):
    task, result = d1
    start = _edit(_after(task, result, 12), task, drop=[("loc_f", "b4", "tgt_b4")],
                  add=[("misaligned", "b4"), ("loc_f", "b4", "near_tgt_b4")])
    again = plan_task(task, start=start)
    assert again.status is PlanStatus.SOLVED
    names = [str(a) for a in again.coarse]
    assert names.index("push(rob0, b4)") < names.index("assemble(rob0, b5)")


def test_a_peg_that_did_not_go_in_is_fastened_first(d1):
    task, result = d1
    start = _after(task, result, 11)  # robot in the assembly area holding peg_c1
    fine = moved_f(start.fine - {in_hand_f("rob0", "peg_c1")}, "peg_c1", "table_1")
    start = Start(task.fine_system.project(frozenset(fine)), frozenset(fine))
    again = plan_task(task, start=start)
    assert again.status is PlanStatus.SOLVED
    assert [str(a) for a in again.coarse[:4]] == ["move(rob0, intermediate_area)", "pick_up(rob0, peg_c1)",
                                                  "move(rob0, assembly_area)", "fasten(rob0, b4, b7, peg_c1)"]
    assert [str(a) for a in again.fine if a.name == "pick_up_f"][0] == "pick_up_f(rob0, peg_c1)"


def test_a_robot_left_near_a_location_moves_back_locally(d1):
    task, result = d1
    start = _after(task, result, 12)
    fine = moved_f(start.fine, "rob0", "near_tgt_peg_c1")
    again = plan_task(task, start=Start(start.coarse, frozenset(fine)))
    assert again.status is PlanStatus.SOLVED
    assert again.fine[0].name in ("move_local", "move_f")
