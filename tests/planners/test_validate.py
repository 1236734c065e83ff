"""validate() replays every layer and rejects a corrupted D1 result, naming layer and step."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.errors import PlanValidationError
from joinery.planners.result import Action, PlanResult, Refinement
from joinery.planners.validate import validate
from tests.planners._instances import planned


@pytest.fixture(scope="module")
def d1(data) -> tuple[BeamTask, PlanResult]:
    return planned(str(data / "d1.xml"), str(data / "ramp_beams.xml"))


def renumbered(actions: list[Action]) -> tuple[Action, ...]:
    return tuple(Action(i + 1, a.name, a.args) for i, a in enumerate(actions))


def with_arg(action: Action, index: int, value: str) -> Action:
    args = list(action.args)
    args[index] = value
    return replace(action, args=tuple(args))


def drop_coarse_pick_up(r: PlanResult) -> PlanResult:
    assert str(r.coarse[1]) == "pick_up(rob0, b4)"
    return replace(r, coarse=r.coarse[:1] + r.coarse[2:])


def drop_last_coarse(r: PlanResult) -> PlanResult:
    return replace(r, coarse=r.coarse[:-1], refinements=r.refinements[:-1])


def swap_fine(r: PlanResult) -> PlanResult:
    fine = list(r.fine)
    assert [str(a) for a in fine[1:3]] == ["move_f(rob0, in_b4)", "pick_up_f(rob0, b4l1)"]
    fine[1], fine[2] = fine[2], fine[1]
    return replace(r, fine=renumbered(fine))


def change_coarse_peg(r: PlanResult) -> PlanResult:
    coarse = list(r.coarse)
    assert str(coarse[11]) == "fasten(rob0, b4, b7, peg_c1)"
    coarse[11] = with_arg(coarse[11], 3, "peg_c2")
    return replace(r, coarse=tuple(coarse))


def change_fine_peg(r: PlanResult) -> PlanResult:
    fine = list(r.fine)
    assert str(fine[19]) == "fasten(rob0, b4j1, b7j1, peg_c1)"
    fine[19] = with_arg(fine[19], 3, "peg_c2")
    return replace(r, fine=tuple(fine))


def skip_trip_to_fasten(r: PlanResult) -> PlanResult:
    assert [str(a) for a in r.coarse[9:12]] == ["move(rob0, intermediate_area)", "move(rob0, assembly_area)",
                                               "fasten(rob0, b4, b7, peg_c1)"]
    return replace(r, coarse=r.coarse[:9] + r.coarse[11:])


def reverse_abstract(r: PlanResult) -> PlanResult:
    return replace(r, abstract=renumbered(list(reversed(r.abstract))))


def drop_refinement(r: PlanResult) -> PlanResult:
    return replace(r, refinements=r.refinements[:-1])


def cut_pick_up_refinement(r: PlanResult) -> PlanResult:
    refinements = list(r.refinements)
    assert refinements[1:3] == [Refinement(1, 1, 3), Refinement(2, 3, 5)]
    refinements[1:3] = [Refinement(1, 1, 2), Refinement(2, 2, 5)]
    return replace(r, refinements=tuple(refinements))


CORRUPTIONS = [
    (drop_coarse_pick_up, "coarse plan, step 5 assemble(rob0, b4): b4 is not held in the assembly area"),
    (drop_last_coarse, "coarse plan does not reach its goal: missing [('fastened', 'b5', 'b8', 'peg_c4')]"),
    (swap_fine, "fine plan, step 2 pick_up_f(rob0, b4l1): b4 is not at above_input_area"),
    (change_coarse_peg, "coarse plan, step 12 fasten(rob0, b4, b7, peg_c2): peg_c2 does not pin b4 to b7"),
    (skip_trip_to_fasten, "coarse plan, step 12 fasten(rob0, b4, b7, peg_c1): peg_c1 is not held in the assembly area"),
    (change_fine_peg, "fine plan, step 20 fasten(rob0, b4j1, b7j1, peg_c2): peg_c2 does not pin b4j1 to b7j1"),
    (reverse_abstract, "abstract plan, step 1 assemble(b8): b8 is not supported by any beam in the assembly"),
    (drop_refinement, "47 coarse actions but 46 refinements"),
    (cut_pick_up_refinement, "fine steps 2..2 do not implement pick_up(rob0, b4)"),
]


@pytest.mark.parametrize(("corrupt", "message"), CORRUPTIONS, ids=[c.__name__ for c, _ in CORRUPTIONS])
def test_corrupted_result_is_rejected(d1, corrupt, message):
    task, result = d1
    validate(task, result)  # the uncorrupted plan passes
    with pytest.raises(PlanValidationError, match=re.escape(message)):
        validate(task, corrupt(result))


def test_fine_actions_beyond_the_last_refinement_are_rejected(d1):
    task, result = d1
    n = len(result.fine)
    assert str(result.fine[-1]) == "fasten(rob0, b5j3, b8j5, peg_c4)"
    extra = (Action(n + 1, "move_f", ("rob0", "app_peg_c4")), Action(n + 2, "move_f", ("rob0", "above_assembly_area")),
             Action(n + 3, "move_f", ("rob0", "above_intermediate_area")))  # the robot leaves the assembly area
    with pytest.raises(PlanValidationError):
        validate(task, replace(result, fine=result.fine + extra))


def test_truncated_fine_plan_is_rejected(d1):
    task, result = d1
    with pytest.raises(PlanValidationError):
        validate(task, replace(result, fine=result.fine[:-1]))
