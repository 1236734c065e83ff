"""Fixtures of the skill tests: the D1 task, a fresh headless world per test, a driver."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.skills import beam_skills
from joinery.domains.beams.skills.context import SkillContext
from joinery.skills.api import SkillCall, SkillOutcome
from tests.conftest import DATA

D1 = DATA / "d1.xml"
RAMP_BEAMS = DATA / "ramp_beams.xml"

SKILLS = {skill.name: skill for skill in beam_skills()}

# The first fine actions of the D1 plan (`joinery plan domains/beams/data/d1.xml --beams ...`).
PICK_B4 = [("move_f", "above_input_area"), ("move_f", "in_b4"), ("pick_up_f", "b4l1")]
PLACE_B4 = PICK_B4 + [("move_f", "above_input_area"), ("move_f", "above_intermediate_area"),
                      ("move_f", "above_assembly_area"), ("move_f", "app_b4"), ("assemble_f_square", "b4j1"),
                      ("putdown_f", "b4l1")]
PEG_C1 = [("move_f", "app_b4"), ("move_f", "above_assembly_area"), ("move_f", "above_intermediate_area"),
          ("move_f", "above_input_area"), ("move_f", "in_peg_c1"), ("pick_up_f", "peg_c1"),
          ("move_f", "above_input_area"), ("move_f", "above_intermediate_area"), ("move_f", "above_assembly_area"),
          ("move_f", "app_peg_c1")]
FASTEN_C1 = ("fasten", "b4j1", "b7j1", "peg_c1")


def call(name: str, *args: str) -> SkillCall:
    return SkillCall(name, ("rob0", *args))


def execute(context: SkillContext, name: str, *args: str) -> SkillOutcome:
    return context.run(SKILLS[name], call(name, *args))


def execute_all(context: SkillContext, steps: Sequence[tuple[str, ...]]) -> list[SkillOutcome]:
    """Run every step; fail the test at the first step that fails."""
    outcomes = []
    for name, *args in steps:
        outcome = execute(context, name, *args)
        assert outcome.success, f"{name}({', '.join(args)}): {outcome.message}"
        outcomes.append(outcome)
    return outcomes


@pytest.fixture(scope="session")
def d1_task() -> BeamTask:
    return BeamTask.load(D1, RAMP_BEAMS)


@pytest.fixture(scope="session")
def d4_task() -> BeamTask:
    return BeamTask.load(DATA / "d4.xml", RAMP_BEAMS)


@pytest.fixture(scope="session")
def d1_reachable(d1_task) -> BeamTask:
    return d1_task


@pytest.fixture
def context(d1_task: BeamTask) -> Iterator[SkillContext]:
    ctx = SkillContext.create(d1_task, seed=0)
    yield ctx
    ctx.world.close()
