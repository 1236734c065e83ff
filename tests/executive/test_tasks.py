"""The shipped task files and the project's own RAMP assemblies they point at."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.executive.config import load_task
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import PlanStatus
from tests.conftest import DATA, PLANNABLE_RAMP

TASKS = DATA / "tasks"
OWN = {"assembly_easy_1": "easy_1", "assembly_easy_2": "easy_2", "assembly_easy_3": "d1",
       "assembly_medium_1": "medium_1", "assembly_medium_2": "d2", "assembly_medium_3": "d3",
       "assembly_hard_2": "hard_2"}
"""RAMP assembly → the project's own file of the same structure."""
TASK_FILES = ["d1", "d2", "d3", "d4", "easy_1", "easy_2", "easy_3", "medium_1", "medium_2", "medium_3", "hard_2"]


def structure(path: Path) -> tuple[dict, dict]:
    root = ET.parse(path).getroot()
    components = {c.get("beam"): (c.get("base") == "True", c.get("flipped") == "True") for c in root.iter("component")}
    connections = {c.get("name"): frozenset((e.get("component"), e.get("joint")) for e in c.iter("element"))
                   for c in root.iter("connection")}
    return components, connections


def test_every_plannable_ramp_assembly_has_an_own_file_and_a_task():
    assert sorted(OWN) == sorted(PLANNABLE_RAMP)
    assert sorted(p.stem for p in TASKS.glob("*.yaml")) == sorted(TASK_FILES)


@pytest.mark.parametrize("name", TASK_FILES)
def test_task_file_loads(name):
    config = load_task(TASKS / f"{name}.yaml")
    assert config.task.assembly.is_file() and config.task.beams == (DATA / "ramp_beams.xml").resolve()
    ramp = f"assembly_{name}"
    expected = OWN.get(ramp, name)
    assert config.task.assembly == (DATA / f"{expected}.xml").resolve()


@pytest.mark.parametrize("ramp_name", PLANNABLE_RAMP)
def test_own_assembly_reproduces_the_ramp_structure(ramp, ramp_name):
    own = DATA / f"{OWN[ramp_name]}.xml"
    published = ramp / f"{ramp_name}.xml"
    assert structure(own) == structure(published)
    assert own.read_bytes() != published.read_bytes()
    assert "<!-- Joinery:" in own.read_text()


@pytest.mark.parametrize("name", ["easy_1", "easy_2", "medium_1", "hard_2"])
def test_new_own_assembly_plans(name):
    task = BeamTask.load(DATA / f"{name}.xml", DATA / "ramp_beams.xml")
    assert plan_task(task, PlanOptions(time_limit=120)).status is PlanStatus.SOLVED
