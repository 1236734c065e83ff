"""Each ASP program on tiny hand-made instances, solved for real by planners.solver."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import pytest

from joinery.domains import INCREMENTAL, PROGRAMS, ROBOT_COARSE
from joinery.domains.beams.planning import facts as beam_facts
from joinery.domains.beams.planning.fluents import things_in_assembly
from joinery.domains.beams.planning.task import ABSTRACT, COARSE, DIAGNOSIS, FINE_MOTION, FINE_TASK, BeamTask
from joinery.domains.beams.planning.transitions import Sequencing
from joinery.planners.problem import Problem
from joinery.planners.result import Action, PlanStatus
from joinery.planners.solver import optimise, plan
from joinery.planners.validate import replay

SEQUENCING = PROGRAMS / "beams/planning/sequencing.lp"
PROBE = Path(__file__).with_name("placeable_probe.lp")


def steps(actions: tuple[Action, ...]) -> list[str]:
    return [f"{a.step} {a}" for a in actions]


def beams(names: str, base: str) -> tuple[tuple[str, ...], ...]:
    return tuple(("beam", b) for b in names.split()) + (("base", base),)


def abstract(instance: tuple[tuple[str, ...], ...], lower: int, upper: int) -> Problem:
    return Problem("abstract", ABSTRACT, instance, frozenset(), (), lower, upper)


def placeable(instance: tuple[tuple[str, ...], ...], assembled: str) -> list[str]:
    """Beams sequencing.lp finds placeable when ``assembled`` are in (one idle step)."""
    problem = Problem("probe", (INCREMENTAL, SEQUENCING, PROBE), instance + (("idle_allowed",),),
                      frozenset(("in_assembly", b) for b in assembled.split()), (), 1, 1)
    outcome = plan(problem)
    assert outcome.status is PlanStatus.SOLVED
    return sorted(f[1] for f in outcome.final if f[0] == "placeable")


# -- abstract layer and sequencing ----------------------------------------------

# c goes into the base a and into b, so b caps c: c first, then b.
THREE = beams("a b c", "a") + (("fits_into", "b", "a"), ("fits_into", "c", "a"), ("fits_into", "c", "b"))


def test_abstract_three_beams_exact_sequence():
    outcome = plan(abstract(THREE, 2, 2))
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.horizon == 2
    assert steps(outcome.actions) == ["1 assemble(c)", "2 assemble(b)"]
    assert sorted(outcome.final) == [("in_assembly", "a"), ("in_assembly", "b"), ("in_assembly", "c")]


# b caps both c and d (each goes into the base a and into b).
CAPPER = beams("a b c d", "a") + (("fits_into", "b", "a"), ("fits_into", "c", "a"), ("fits_into", "c", "b"),
                                  ("fits_into", "d", "a"), ("fits_into", "d", "b"))


def test_capping_beam_waits_for_every_beam_it_caps():
    assert placeable(CAPPER, "a") == ["c", "d"]
    assert placeable(CAPPER, "a c") == ["d"]
    assert placeable(CAPPER, "a c d") == ["b"]
    outcome = plan(abstract(CAPPER, 3, 3))
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.actions[-1].args == ("b",)
    assert sorted(a.args[0] for a in outcome.actions[:2]) == ["c", "d"]


# x goes into a and y (capped by both); z is a bystander on the base.
ENCLOSED = beams("a x y z", "a") + (("fits_into", "x", "a"), ("fits_into", "x", "y"), ("fits_into", "y", "a"),
                                    ("fits_into", "z", "a"))


def test_capped_beam_cannot_go_in_once_both_cappers_are_in():
    assert placeable(ENCLOSED, "a") == ["x", "z"]
    assert placeable(ENCLOSED, "a y") == ["z"]
    started = Problem("abstract", ABSTRACT, ENCLOSED, frozenset({("in_assembly", "y")}), (), 2, 2)
    assert plan(started).status is PlanStatus.UNSATISFIABLE


# m stands on the base a and passes through f, which also stands on a.
THROUGH = beams("a f m", "a") + (("fits_into", "f", "a"), ("fits_into", "m", "a"), ("fits_through", "m", "f"))


def test_beam_that_another_passes_through_comes_first():
    assert placeable(THROUGH, "a") == ["f", "m"]
    assert placeable(THROUGH, "a m") == []
    assert placeable(THROUGH, "a f") == ["m"]
    outcome = plan(abstract(THROUGH, 2, 2))
    assert steps(outcome.actions) == ["1 assemble(f)", "2 assemble(m)"]


# m goes into a and g (g caps it); x is joined only by m passing through it.
THREADED = beams("a g m x", "a") + (("fits_into", "m", "a"), ("fits_into", "m", "g"), ("fits_through", "m", "x"))


def test_threaded_only_cross_piece_goes_on_while_its_carrier_has_an_open_end():
    assert placeable(THREADED, "a") == ["m"]
    assert placeable(THREADED, "a m") == ["g", "x"]
    assert placeable(THREADED, "a m x") == ["g"]
    assert placeable(THREADED, "a g m") == []
    outcome = plan(abstract(THREADED, 3, 3))
    assert steps(outcome.actions) == ["1 assemble(m)", "2 assemble(x)", "3 assemble(g)"]


# m passes through f, f goes into g, m goes into the base and into g (g caps m): a cycle.
CYCLE = beams("base f g m", "base") + (("fits_through", "m", "f"), ("fits_into", "f", "g"),
                                       ("fits_into", "m", "base"), ("fits_into", "m", "g"))


def test_cycle_has_no_abstract_sequence():
    outcome = plan(abstract(CYCLE, 3, 3))
    assert outcome.status is PlanStatus.UNSATISFIABLE


def test_diagnosis_reports_the_beams_that_cannot_be_placed():
    problem = Problem("diagnosis", DIAGNOSIS, CYCLE + (("idle_allowed",),), frozenset(), (), 3, 3)
    outcome = optimise(problem, 3, (), "diagnose")
    assert outcome.status is PlanStatus.SOLVED
    assert sorted(things_in_assembly(outcome.final)) == ["base", "g", "m"]
    assert [str(a) for a in outcome.actions] == ["assemble(m)", "assemble(g)"]  # an idle step may come anywhere


@pytest.mark.parametrize("name", ["d1", "d2", "d3", "d4"])
def test_sequencing_program_agrees_with_python_replay_in_every_state(data, name):
    """placeable/2 of sequencing.lp equals the validator's rule for every set of assembled beams."""
    assembly = BeamTask.load(data / f"{name}.xml", data / "ramp_beams.xml").assembly
    instance = tuple(beam_facts.sequencing_facts(assembly))
    rules = Sequencing(assembly)
    for k in range(len(assembly.movable) + 1):
        for subset in itertools.combinations(assembly.movable, k):
            assembled = {assembly.base, *subset}
            expected = sorted(b for b in assembly.components if rules.why_not_placeable(b, assembled) is None)
            assert placeable(instance, " ".join(sorted(assembled))) == expected, sorted(assembled)


# -- robot coarse program -------------------------------------------------------

ROBOT = (("robot", "r"), ("thing", "t"), ("thing", "u"), ("place", "p1"), ("place", "p2"),
         ("next_to", "p1", "p2"))
HOLDING_T = frozenset({("loc", "r", "p1"), ("loc", "t", "p1"), ("in_hand", "r", "t"), ("loc", "u", "p2")})


def robot_problem(lower: int, upper: int, goal=(("in_hand", "r", "u"), ("loc", "t", "p1"))) -> Problem:
    return Problem("robot", ROBOT_COARSE, ROBOT, HOLDING_T, goal, lower, upper)


def test_robot_coarse_put_down_move_pick_up():
    outcome = plan(robot_problem(1, 6))
    assert outcome.status is PlanStatus.SOLVED
    assert steps(outcome.actions) == ["1 putdown(r, t)", "2 move(r, p2)", "3 pick_up(r, u)"]
    assert sorted(outcome.final) == [("in_hand", "r", "u"), ("loc", "r", "p2"), ("loc", "t", "p1"),
                                     ("loc", "u", "p2")]


def test_robot_coarse_holds_one_thing_at_a_time():
    problem = Problem("robot", ROBOT_COARSE, ROBOT,
                      frozenset({("loc", "r", "p1"), ("loc", "t", "p1"), ("in_hand", "r", "t"), ("loc", "u", "p1")}),
                      (("in_hand", "r", "u"),), 1, 4)
    outcome = plan(problem)
    assert steps(outcome.actions) == ["1 putdown(r, t)", "2 pick_up(r, u)"]


# -- beam coarse and fine programs on D1 ------------------------------------------

D1_FIRST_GOAL = (("in_assembly", "b4"), ("fastened", "b4", "b7", "peg_c1"))


@pytest.fixture(scope="module")
def d1(data) -> BeamTask:
    return BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")


def test_coarse_first_subgoal_of_d1(d1):
    problem = d1.coarse_problem(d1.coarse_initial(), D1_FIRST_GOAL, "coarse 1")
    assert problem.programs == COARSE
    outcome = plan(problem)
    assert outcome.status is PlanStatus.SOLVED
    assert steps(outcome.actions) == [
        "1 move(rob0, input_area)", "2 pick_up(rob0, b4)", "3 move(rob0, intermediate_area)",
        "4 move(rob0, assembly_area)", "5 assemble(rob0, b4)", "6 putdown(rob0, b4)",
        "7 move(rob0, intermediate_area)", "8 move(rob0, input_area)", "9 pick_up(rob0, peg_c1)",
        "10 move(rob0, intermediate_area)", "11 move(rob0, assembly_area)", "12 fasten(rob0, b4, b7, peg_c1)"]
    assert set(D1_FIRST_GOAL) <= outcome.final


def test_coarse_plans_from_a_state_holding_a_peg_of_a_misaligned_beam(d1):
    state = frozenset({("in_assembly", b) for b in ("b7", "b4", "b5", "b8")}
                      | {("loc", b, "assembly_area") for b in ("b7", "b4", "b5", "b8", "rob0", "peg_c3")}
                      | {("misaligned", "b8"), ("in_hand", "rob0", "peg_c3")})
    goal = (("fastened", "b4", "b8", "peg_c3"),)
    by_hand = [Action(i + 1, name, ("rob0", *args)) for i, (name, args) in enumerate([
        ("move", ("intermediate_area",)), ("putdown", ("peg_c3",)), ("move", ("assembly_area",)), ("push", ("b8",)),
        ("move", ("intermediate_area",)), ("pick_up", ("peg_c3",)), ("move", ("assembly_area",)),
        ("fasten", ("b4", "b8", "peg_c3"))])]
    assert set(goal) <= replay(d1.coarse_system, state, by_hand, "coarse")[-1]  # a plan exists
    problem = d1.coarse_problem(state, goal, "replan")
    assert problem.upper >= len(by_hand)
    outcome = plan(problem)
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.horizon <= len(by_hand)


def test_fine_motion_for_the_first_coarse_action_of_d1(d1):
    before = d1.coarse_initial()
    action = Action(1, "move", ("rob0", "input_area"))
    problem = d1.fine_problem(d1.fine_initial(), before, action, d1.coarse_system.apply(before, action), True)
    assert problem.programs == FINE_MOTION
    outcome = plan(problem)
    assert outcome.status is PlanStatus.SOLVED
    assert steps(outcome.actions) == ["1 move_f(rob0, above_input_area)"]
    assert sorted(outcome.final) == [("loc_f", "rob0", "above_input_area")]


def test_fine_task_for_the_first_insertion_of_d1(d1):
    """After carrying b4 above the assembly area, assemble(b4) is an approach and a square insertion."""
    system = d1.fine_system
    fine = d1.fine_initial()
    for name, args in [("move_f", ("rob0", "above_input_area")), ("move_f", ("rob0", "in_b4")),
                       ("pick_up_f", ("rob0", "b4l1")), ("move_f", ("rob0", "above_input_area")),
                       ("move_f", ("rob0", "above_intermediate_area")), ("move_f", ("rob0", "above_assembly_area"))]:
        fine = system.apply(fine, Action(0, name, args))
    before = system.project(fine)
    action = Action(5, "assemble", ("rob0", "b4"))
    assert d1.coarse_system.check(before, action) is None
    problem = d1.fine_problem(fine, before, action, d1.coarse_system.apply(before, action), True)
    assert problem.programs == FINE_TASK
    outcome = plan(problem)
    assert outcome.status is PlanStatus.SOLVED
    assert steps(outcome.actions) == ["1 move_f(rob0, app_b4)", "2 assemble_f_square(rob0, b4j1)"]
    assert sorted(f for f in outcome.final if f[1] in ("b4", "rob0")) == [
        ("in_assembly", "b4"), ("in_hand_f", "rob0", "b4l1"), ("loc_f", "b4", "tgt_b4"), ("loc_f", "rob0", "tgt_b4")]


# -- horizon bounds ---------------------------------------------------------------

def test_lower_bound_at_the_optimum_needs_one_horizon(d1):
    problem = d1.coarse_problem(d1.coarse_initial(), D1_FIRST_GOAL, "coarse 1")
    assert problem.lower == 12
    outcome = plan(problem)
    assert (outcome.horizon, outcome.horizons_tried) == (12, 1)
    outcome = plan(abstract(THREE, 2, 5))
    assert (outcome.horizon, outcome.horizons_tried) == (2, 1)


def test_lower_bound_below_the_optimum_finds_the_same_length():
    outcome = plan(abstract(THREE, 1, 5))
    assert outcome.status is PlanStatus.SOLVED
    assert (outcome.horizon, outcome.horizons_tried) == (2, 2)
    assert steps(outcome.actions) == ["1 assemble(c)", "2 assemble(b)"]
    outcome = plan(robot_problem(1, 6))
    assert (outcome.horizon, outcome.horizons_tried) == (3, 3)


def test_lower_bound_zero_finds_the_same_length():
    outcome = plan(abstract(THREE, 0, 5))
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.horizon == 2
    assert steps(outcome.actions) == ["1 assemble(c)", "2 assemble(b)"]


def test_goal_holding_at_the_start_is_a_plan_of_length_zero_ending_in_the_initial_state():
    outcome = plan(robot_problem(0, 6, goal=(("loc", "t", "p1"),)))
    assert (outcome.status, outcome.horizon, outcome.actions) == (PlanStatus.SOLVED, 0, ())
    assert outcome.final == HOLDING_T


def test_upper_bound_below_the_optimum_is_unsatisfiable(d1):
    outcome = plan(abstract(THREE, 1, 1))
    assert outcome.status is PlanStatus.UNSATISFIABLE
    assert outcome.actions == ()
    assert plan(robot_problem(1, 2)).status is PlanStatus.UNSATISFIABLE
    problem = d1.coarse_problem(d1.coarse_initial(), D1_FIRST_GOAL, "coarse 1")
    assert plan(replace(problem, lower=10, upper=11)).status is PlanStatus.UNSATISFIABLE
