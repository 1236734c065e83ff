"""The PDDL export has the coarse layer's semantics: Fast Downward's plans replay through CoarseSystem."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from joinery.domains.beams.planning.pddl import coarse_actions, pddl_names, write_pddl
from joinery.domains.beams.planning.task import BeamTask
from joinery.planners import solver
from joinery.planners.peer import fast_downward, fast_downward_driver, parse_plan
from joinery.planners.result import Action, PlanStatus
from joinery.planners.validate import replay

CASES = {
    "d1": ("data", "d1.xml", "ramp_beams.xml"),
    "assembly_medium_1": ("ramp", "assembly_medium_1.xml", "thesis/beamset.xml"),
}
"""Assembly and beam set of each case, relative to the ``data`` or ``ramp`` fixture."""
_NAME = re.compile(r"[a-z][a-z0-9_-]*")


@pytest.fixture(scope="module")
def driver() -> Path:
    found = fast_downward_driver()
    if found is None:
        pytest.skip("Fast Downward is not installed "
                    "(up-fast-downward's fast-downward.py or its search binary is missing)")
    return found


def _task(request: pytest.FixtureRequest, name: str) -> BeamTask:
    root, assembly, beams = CASES[name]
    folder: Path = request.getfixturevalue(root)
    return BeamTask.load(folder / assembly, folder / beams)


def test_pddl_names_are_valid_and_unique() -> None:
    names = pddl_names(["b1", "B1", "2x", "peg c1", "peg_c1"])
    assert names["b1"] == "b1" and names["peg_c1"] == "peg_c1"
    assert all(_NAME.fullmatch(n) for n in names.values())
    assert len(set(names.values())) == len(names)


def test_write_pddl_writes_domain_and_problem(request: pytest.FixtureRequest, tmp_path: Path) -> None:
    task = _task(request, "d1")
    domain, problem = write_pddl(task, tmp_path / "out")
    assert (domain.name, problem.name) == ("domain.pddl", "d1.pddl")
    text = problem.read_text()
    assert "(:domain beams-coarse)" in text and "(fastened b4 b7 peg_c1)" in text
    assert "distance" not in text  # read only by the ASP remaining-work bound


def test_parse_plan_skips_comments() -> None:
    assert parse_plan("(move rob0 input_area)\n(pick_up rob0 b4)\n; cost = 2 (unit cost)\n") == (
        Action(1, "move", ("rob0", "input_area")), Action(2, "pick_up", ("rob0", "b4")))


@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_downward_plan_replays_through_coarse_system(name: str, driver: Path, request: pytest.FixtureRequest,
                                                         tmp_path: Path) -> None:
    task = _task(request, name)
    domain, problem = write_pddl(task, tmp_path)
    result = fast_downward(domain, problem, time_limit=60)
    assert result.status is PlanStatus.SOLVED, result.reason
    states = replay(task.coarse_system, task.coarse_initial(), coarse_actions(task, result.actions), "fast downward")
    missing = [g for g in task.full_goal() if g not in states[-1]]
    assert not missing


@pytest.mark.parametrize("name", sorted(CASES))
def test_shortest_pddl_plan_is_as_long_as_the_asp_coarse_optimum(
        name: str, driver: Path, request: pytest.FixtureRequest, tmp_path: Path) -> None:
    """Neither encoding allows a shorter plan than the other (blind A* is optimal and supports axioms)."""
    task = _task(request, name)
    initial, goal = task.coarse_initial(), task.full_goal()
    ours = solver.plan(task.coarse_problem(initial, goal, "whole coarse task"))
    optimal = fast_downward(*write_pddl(task, tmp_path), time_limit=60, search="astar(blind())")
    assert ours.status is optimal.status is PlanStatus.SOLVED
    assert len(optimal.actions) == len(ours.actions)
    replay(task.coarse_system, initial, coarse_actions(task, optimal.actions), "fast downward (optimal)")
