"""End-to-end planning: every plan the pipeline returns is solved and passes replay."""

from __future__ import annotations

from pathlib import Path

import pytest

from joinery.domains.beams.model.assembly import FitKind
from joinery.domains.beams.planning.bounds import coarse_lower_bound
from joinery.domains.beams.planning.task import BeamTask
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import PlanResult, PlanStatus
from joinery.planners.validate import replay, validate
from tests.conftest import PLANNABLE_RAMP
from tests.planners._instances import planned, write_unsolvable

# (fixture naming the folder, assembly, beam set), both relative to that folder
SHIPPED = [("data", f"d{i}.xml", "ramp_beams.xml") for i in range(1, 5)]
THESIS = [("ramp", f"thesis/d{i}.xml", "thesis/beamset.xml") for i in range(1, 5)]
BENCHMARK = [("ramp", f"{name}.xml", beamset)
             for name in PLANNABLE_RAMP for beamset in ("example_beamset_latest.xml", "thesis/beamset.xml")]
CASES = SHIPPED + THESIS + BENCHMARK


def plan_of(assembly: Path, beamset: Path, layers: int = 3, prune: bool = True) -> tuple[BeamTask, PlanResult]:
    return planned(str(assembly), str(beamset), layers, prune)


def check_numbering(result: PlanResult) -> None:
    """Steps count 1..N in every layer and the refinements tile the fine plan in coarse order."""
    for plan in (result.abstract, result.coarse, result.fine):
        assert [a.step for a in plan] == list(range(1, len(plan) + 1))
    assert [r.coarse_index for r in result.refinements] == list(range(len(result.coarse)))
    ends = [0] + [r.fine_end for r in result.refinements]
    assert [r.fine_start for r in result.refinements] == ends[:-1]
    assert ends[-1] == len(result.fine)
    assert all(r.fine_end > r.fine_start for r in result.refinements)


@pytest.mark.parametrize(("folder", "assembly", "beamset"), CASES,
                         ids=[f"{f}/{a.removesuffix('.xml')}+{b.removesuffix('.xml')}" for f, a, b in CASES])
def test_plan_is_solved_and_validated(request, folder, assembly, beamset):
    root = request.getfixturevalue(folder)
    task, result = plan_of(root / assembly, root / beamset)
    assert result.status is PlanStatus.SOLVED, result.reason
    assert result.reason is None
    validate(task, result)
    assert len(result.abstract) == len(task.assembly.movable)
    assert len(result.fine) >= len(result.coarse) > len(result.abstract)
    check_numbering(result)


def test_d1_plan_lengths(data):
    task, result = plan_of(data / "d1.xml", data / "ramp_beams.xml")
    assert (len(result.abstract), len(result.coarse), len(result.fine)) == (3, 47, 92)  # current behaviour
    assert len(result.abstract) == len(task.assembly.movable)
    # each coarse segment is a shortest plan for its subgoal: it ends where the subgoal first holds
    states = replay(task.coarse_system, task.coarse_initial(), result.coarse, "coarse")
    start, bounds = 0, []
    for goal in task.subgoals(result.abstract, task.coarse_initial()):
        bounds.append(coarse_lower_bound(task.assembly, states[start], goal))
        end = next(i for i in range(start, len(states)) if set(goal) <= states[i])
        assert end - start >= bounds[-1], goal
        start = end
    assert start == len(result.coarse)
    assert len(result.coarse) >= sum(bounds)
    assert len(result.fine) >= len(result.coarse)


@pytest.mark.parametrize("name", ["d1", pytest.param("d2", marks=pytest.mark.slow)])  # d2: about 10 s
def test_two_layers_give_the_coarse_length_of_three_layers(data, name):
    task, three = plan_of(data / f"{name}.xml", data / "ramp_beams.xml")
    _, two = plan_of(data / f"{name}.xml", data / "ramp_beams.xml", layers=2)
    assert two.status is PlanStatus.SOLVED
    assert two.abstract == ()
    assert len(two.coarse) == len(three.coarse)
    validate(task, two)
    check_numbering(two)


@pytest.mark.parametrize("name", ["d1", "d2", "d3", "d4"])
def test_no_prune_gives_plans_of_equal_length(data, name):
    task, pruned = plan_of(data / f"{name}.xml", data / "ramp_beams.xml")
    _, full = plan_of(data / f"{name}.xml", data / "ramp_beams.xml", prune=False)
    assert full.status is PlanStatus.SOLVED
    validate(task, full)
    lengths = [(len(r.abstract), len(r.coarse), len(r.fine)) for r in (pruned, full)]
    assert lengths[0] == lengths[1]


@pytest.mark.parametrize(("name", "connection", "fasten"), [
    ("assembly_medium_1", "C4", ("rob0", "b1", "b9", "peg_c4")),
    ("assembly_hard_2", "C6", ("rob0", "b6", "b9", "peg_c6")),
])
def test_through_connections_are_fastened(ramp, name, connection, fasten):
    task, result = plan_of(ramp / f"{name}.xml", ramp / "thesis" / "beamset.xml")
    through = next(c for c in task.assembly.connections if c.name == connection)
    assert through.kind is FitKind.THROUGH
    assert (through.male_beam, through.female_beam, through.peg) == fasten[1:]
    assert [a.args for a in result.coarse if a.name == "fasten" and a.args[3] == through.peg] == [fasten]
    assert [a.args for a in result.fine if a.name == "fasten" and a.args[3] == through.peg] == [
        ("rob0", through.male_joint, through.female_joint, through.peg)]


def test_tiny_time_limit_gives_timeout(data):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    result = plan_task(task, PlanOptions(time_limit=1e-4))
    assert result.status is PlanStatus.TIMEOUT
    assert "time limit reached" in (result.reason or "")
    assert result.as_dict()["status"] == "timeout"


def test_assembly_without_a_sequence_is_unsatisfiable_with_its_unplaceable_beams(tmp_path):
    task = BeamTask.load(*write_unsolvable(tmp_path))
    result = plan_task(task)
    assert result.status is PlanStatus.UNSATISFIABLE
    assert (result.abstract, result.coarse, result.fine) == ((), (), ())
    assert result.reason == "no assembly sequence exists for cycle: beams that cannot be placed: f"
    assert task.unsolvable_reason(task.coarse_initial(), None) == result.reason
