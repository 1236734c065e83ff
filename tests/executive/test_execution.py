"""Tick-by-tick tests of the executive tree with a scripted world and scripted skills."""

from __future__ import annotations

import json
import time

import numpy as np
import py_trees
import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.plugin import BeamCellTask, BeamEpisode
from joinery.executive.config import TaskConfig, task_for
from joinery.executive.faults import FaultInjector
from joinery.executive.record import RunRecord
from joinery.executive.runtime import Runtime
from joinery.executive.tree import build_tree
from joinery.planners.pipeline import PlanOptions
from joinery.skills.registry import SkillRegistry
from tests.conftest import DATA

from .scripted import ScriptedPlugin, ScriptedWorld


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def _runtime(tmp_path, plugin: ScriptedPlugin) -> Runtime:
    task = BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml")
    world = ScriptedWorld(task)
    registry = SkillRegistry()
    registry.add(plugin, "scripted")
    cell_task = BeamCellTask(task, observation="ground_truth")
    return Runtime(domain="beams", task=cell_task, episode=BeamEpisode(cell_task, world, 0), skills=registry,
                   record=RunRecord(tmp_path, sim_clock=lambda: world.time),
                   options=PlanOptions(), faults=FaultInjector({}, np.random.default_rng(0)))


def d1_config() -> TaskConfig:
    return task_for("beams", {"assembly": str(DATA / "d1.xml"), "beams": str(DATA / "ramp_beams.xml")}, DATA)


def _tree(runtime: Runtime):
    tree = build_tree(d1_config())
    tree.setup(timeout=15, runtime=runtime)
    return tree


def _tick(tree) -> None:
    """One tick; while a plan is being made (no world step) give the planner the CPU."""
    world = tree.root.decorated.children[0].runtime.world
    steps = world.steps
    tree.tick()
    if world.steps == steps:
        time.sleep(0.001)


def _tick_to_end(tree, seconds=60.0) -> py_trees.common.Status:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        _tick(tree)
        if tree.root.status in (py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE):
            return tree.root.status
    raise AssertionError("the tree did not finish")


def _events(record: RunRecord) -> list[dict]:
    return [json.loads(line) for line in record.events_path.read_text().splitlines()]


def test_first_ticks_observe_then_plan_without_blocking(tmp_path):
    runtime = _runtime(tmp_path, ScriptedPlugin())
    tree = _tree(runtime)
    tree.tick()
    build = tree.root.decorated
    assert build.children[0].status is py_trees.common.Status.SUCCESS  # observed
    assert build.children[1].status in (py_trees.common.Status.RUNNING, py_trees.common.Status.SUCCESS)
    assert runtime.world.steps == 0  # no skill runs while the plan is being made


def test_d1_is_built_action_by_action(tmp_path):
    plugin = ScriptedPlugin()
    runtime = _runtime(tmp_path, plugin)
    assert _tick_to_end(_tree(runtime)) is py_trees.common.Status.SUCCESS
    observed = runtime.episode.observe()
    assert sum(1 for f in observed.fine if f[0] == "fastened_f") == 4
    events = _events(runtime.record)
    starts = [e for e in events if e["kind"] == "action_start"]
    skipped = [e for e in events if e["kind"] == "action_end" and e["status"] == "skipped"]
    assert skipped and all(e["action"].startswith("push") for e in skipped)  # nothing was knocked: no pushes
    assert len(starts) + len(skipped) == 92 and runtime.replans == 0
    assert runtime.world.steps == 2 * len(starts)  # two control periods per scripted action
    assert [e["t_sim"] for e in events] == sorted(e["t_sim"] for e in events)


def test_a_failed_fasten_is_replanned_from_the_observed_state(tmp_path):
    plugin = ScriptedPlugin(fasten=1)
    runtime = _runtime(tmp_path, plugin)
    assert _tick_to_end(_tree(runtime)) is py_trees.common.Status.SUCCESS
    assert runtime.replans == 1 and runtime.failures == {"fasten": 1}
    kinds = [e["kind"] for e in _events(runtime.record)]
    assert kinds.count("plan") == 2 and "replan" in kinds
    fastens = [str(c) for c in plugin.skills["fasten"].calls]
    assert fastens[0] == fastens[1]  # the same peg again, from the robot's observed place


def test_a_knocked_beam_is_pushed_back_after_replanning(tmp_path):
    plugin = ScriptedPlugin()
    runtime = _runtime(tmp_path, plugin)
    tree = _tree(runtime)
    knocked = False
    end = time.monotonic() + 60
    while time.monotonic() < end:
        _tick(tree)
        if not knocked and len(plugin.skills["fasten"].calls) == 1 and runtime.world.held() is None:  # b4 pegged
            runtime.world.knock("b4")
            knocked = True
        if tree.root.status is py_trees.common.Status.SUCCESS:
            break
    assert tree.root.status is py_trees.common.Status.SUCCESS
    pushes = [str(c) for c in plugin.skills["push"].calls]
    assert "push(rob0, b4)" in pushes
    assert runtime.replans >= 1


def test_a_skill_that_always_fails_ends_after_the_replan_budget(tmp_path):
    plugin = ScriptedPlugin(pick_up_f=1000)
    runtime = _runtime(tmp_path, plugin)
    assert _tick_to_end(_tree(runtime)) is py_trees.common.Status.FAILURE
    assert runtime.replans == d1_config().max_replans  # the budget, never one more
    events = _events(runtime.record)
    assert sum(1 for e in events if e["kind"] == "replan") == runtime.replans
    assert sum(1 for e in events if e["kind"] == "plan") == runtime.replans + 1


class Raising:
    """A skill that raises in its second control period."""

    name = "pick_up_f"

    def run(self, context, call):
        yield
        raise RuntimeError("gripper firmware fault")


def test_a_skill_that_raises_is_reported_with_its_plugin_and_its_traceback_is_kept(tmp_path):
    plugin = ScriptedPlugin()
    plugin.skills["pick_up_f"] = Raising()  # type: ignore[assignment]
    runtime = _runtime(tmp_path, plugin)
    tree = _tree(runtime)
    while not any(e["kind"] == "replan" for e in _events(runtime.record)):
        _tick(tree)
    events = _events(runtime.record)
    (error,) = [e for e in events if e["kind"] == "error"]
    assert error["where"] == "skill" and error["skill"] == "pick_up_f" and error["plugin"] == "plugin scripted (local)"
    assert "Traceback" in error["message"] and "gripper firmware fault" in error["message"]
    failed = next(e for e in events if e["kind"] == "action_end" and e["status"] == "failure")
    assert "skill pick_up_f (plugin scripted (local)) raised RuntimeError: gripper firmware fault" in failed["message"]
    assert runtime.failures == {"pick_up_f": 1}


def test_a_task_without_a_plan_stops_saying_so(tmp_path):
    from joinery.executive.run import _stop_reason

    runtime = _runtime(tmp_path, ScriptedPlugin())
    runtime.options = PlanOptions(time_limit=1e-6)  # no planner finds a plan this fast
    tree = _tree(runtime)
    assert _tick_to_end(tree) is py_trees.common.Status.FAILURE
    config = d1_config()
    assert runtime.plans_failed == config.max_replans + 1 and runtime.replans == config.max_replans
    reason = _stop_reason(config, runtime, tree, complete=False)
    assert reason.startswith("no plan (timeout: ") and reason.endswith(f"after {config.max_replans} replan(s)")
