"""Behaviour lifecycle, tick by tick: a pre-empted planner is cancelled and its thread
stopped; a pre-empted skill is closed and can let go of what it holds."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field, replace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from joinery.domains.beams.model.ladder import write_ladder
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.plugin import BeamCellTask, BeamEpisode
from joinery.executive.behaviours import Execute, Plan
from joinery.executive.config import task_for
from joinery.executive.faults import FaultInjector
from joinery.executive.record import RunRecord, read_events
from joinery.executive.runtime import Runtime
from joinery.executive.tree import build_tree
from joinery.hookspecs import hookimpl
from joinery.planners.pipeline import PlanOptions
from joinery.skills.api import SkillCall, SkillOutcome
from joinery.skills.registry import SkillRegistry
from tests.conftest import DATA

from .scripted import FINE_ACTIONS, ScriptedWorld


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


@dataclass
class Holding:
    """A skill that grasps, then runs until it is stopped; it lets go when closed."""

    name: str
    held: list[str] = field(default_factory=list)
    released: list[str] = field(default_factory=list)

    def run(self, context, call: SkillCall):
        self.held.append(str(call))
        try:
            while True:
                yield
        finally:
            self.released.append(str(call))
        return SkillOutcome(True)  # pragma: no cover - never reached


class HoldingPlugin:
    def __init__(self) -> None:
        self.skills = {n: Holding(n) for n in FINE_ACTIONS}

    @hookimpl
    def joinery_register_skills(self, register):
        for skill in self.skills.values():
            register(skill)


def _runtime(tmp_path, task: BeamTask, plugin) -> Runtime:
    world = ScriptedWorld(task)
    registry = SkillRegistry()
    registry.add(plugin, "holding")
    cell_task = BeamCellTask(task, observation="ground_truth")
    return Runtime(domain="beams", task=cell_task, episode=BeamEpisode(cell_task, world, 0), skills=registry,
                   record=RunRecord(tmp_path / "run", lambda: world.time),
                   options=PlanOptions(), faults=FaultInjector({}, np.random.default_rng(0)))


def _tree(tmp_path, runtime: Runtime, seconds: float, children: str) -> py_trees.trees.BehaviourTree:
    path = tmp_path / "tree.yaml"
    path.write_text(f"timeout:\n  name: Deadline\n  seconds: {seconds}\n  child:\n    sequence:\n"
                    f"      name: Build\n      children: [{children}]\n")
    config = task_for("beams", {"assembly": str(DATA / "d1.xml"), "beams": str(DATA / "ramp_beams.xml")}, DATA)
    tree = build_tree(replace(config, tree=path))
    tree.setup(timeout=15, runtime=runtime)
    return tree


def _find(tree: py_trees.trees.BehaviourTree, kind: type) -> py_trees.behaviour.Behaviour:
    return next(b for b in tree.root.iterate() if isinstance(b, kind))


def _tick_until_done(tree: py_trees.trees.BehaviourTree, limit: float = 60.0) -> list[Status]:
    statuses = []
    end = time.monotonic() + limit
    while time.monotonic() < end:
        tree.tick()
        statuses.append(tree.root.status)
        if tree.root.status is not Status.RUNNING:
            return statuses
        time.sleep(0.01)
    raise AssertionError("the tree did not finish")


def test_a_timeout_cancels_the_planner_and_leaves_no_thread_running(tmp_path):
    assembly, beams = write_ladder(12, tmp_path / "ladder")  # takes the planner far longer than the timeout
    runtime = _runtime(tmp_path, BeamTask.load(assembly, beams), HoldingPlugin())
    tree = _tree(tmp_path, runtime, 0.3, "{observe: {}}, {plan: {}}")
    before = set(threading.enumerate())
    statuses = _tick_until_done(tree)
    plan = _find(tree, Plan)
    assert statuses[0] is Status.RUNNING and statuses[-1] is Status.FAILURE  # the deadline passed
    assert plan.status is Status.INVALID  # pre-empted, so terminated
    assert plan.cancel.is_set() and not plan.thread.is_alive()
    assert set(threading.enumerate()) <= before
    kinds = [e["kind"] for e in read_events(runtime.record.events_path)]
    assert "plan" not in kinds and "error" not in kinds  # a cancelled plan is neither a plan nor an error


def test_a_pre_empted_skill_is_closed_and_lets_go(tmp_path):
    plugin = HoldingPlugin()
    runtime = _runtime(tmp_path, BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml"), plugin)
    tree = _tree(tmp_path, runtime, 2.0, "{observe: {}}, {plan: {}}, {execute: {}}")
    statuses = _tick_until_done(tree)
    assert statuses[-1] is Status.FAILURE and Status.RUNNING in statuses
    execute = _find(tree, Execute)
    assert execute.status is Status.INVALID and execute.run is None
    first = runtime.record.events_path
    started = [skill for skill in plugin.skills.values() if skill.held]
    assert len(started) == 1 and started[0].held == started[0].released  # closed once, while running
    ends = [e for e in read_events(first) if e["kind"] == "action_end"]
    assert ends[-1]["status"] == "interrupted" and ends[-1]["action"] == started[0].held[0]


def test_stopping_a_finished_planner_is_harmless(tmp_path):
    runtime = _runtime(tmp_path, BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml"), HoldingPlugin())
    tree = _tree(tmp_path, runtime, 60.0, "{observe: {}}, {plan: {}}")
    assert _tick_until_done(tree)[-1] is Status.SUCCESS
    plan = _find(tree, Plan)
    tree.root.stop(Status.INVALID)
    assert not plan.cancel.is_set() and not plan.thread.is_alive()


EXIT_WHILE_PLANNING = """
import sys
from pathlib import Path
from tests.executive.test_lifecycle import HoldingPlugin, _runtime, _tree
from joinery.domains.beams.model.ladder import write_ladder
from joinery.domains.beams.planning.task import BeamTask
out = Path(sys.argv[1])
assembly, beams = write_ladder(12, out / "ladder")
runtime = _runtime(out, BeamTask.load(assembly, beams), HoldingPlugin())
tree = _tree(out, runtime, 60.0, "{observe: {}}, {plan: {}}")
tree.tick()
assert tree.root.status.value == "RUNNING"
import time
time.sleep(float(sys.argv[2]))
"""


@pytest.mark.parametrize("pause", [0.0, 0.2, 0.5, 1.0])
def test_the_process_can_exit_while_a_planner_thinks(tmp_path, pause):
    """A planner thread left inside clingo at exit would abort the process (exit 134)."""
    import subprocess
    import sys

    repository = DATA.parent.parent.parent
    run = subprocess.run([sys.executable, "-c", EXIT_WHILE_PLANNING, str(tmp_path), str(pause)], cwd=repository,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "terminate called" not in run.stderr
