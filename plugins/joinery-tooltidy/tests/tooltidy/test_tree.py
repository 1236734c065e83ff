"""Tool Tidy's tree (``tree.yaml``: retry(until_goal(sequence[observe, plan, execute]))) ticked
tick by tick on a scripted cell with scripted skills (``scripted.py``) and the real planner:
a first round that only perceives, a second that tidies; a slipped tool, a renamed tool and a
class the workbench lacks, each sent round the retry."""

from __future__ import annotations

import json
import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from joinery.domains.registry import DomainRegistry
from joinery.executive.config import TaskConfig, load_task
from joinery.executive.faults import FaultInjector
from joinery.executive.record import RunRecord, RunStatus
from joinery.executive.run import _stop_reason
from joinery.executive.runtime import REPEATS, Runtime
from joinery.executive.tree import build_tree
from joinery.skills.registry import SkillRegistry

from .conftest import TASKS
from .scripted import ScriptedCell, ScriptedPlugin


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def _domains(tooltidy) -> DomainRegistry:
    domains = DomainRegistry()
    domains.add(tooltidy.plugin, "tooltidy")
    return domains


def _config(tooltidy, name: str) -> TaskConfig:
    return load_task(TASKS / f"{name}.yaml", domains=_domains(tooltidy))


def _run(tooltidy, tmp_path, name: str = "tidy_4", plugin: ScriptedPlugin | None = None, **cell):
    """The task's tree set up on a scripted cell: (config, tree, runtime, plugin)."""
    config = _config(tooltidy, name)
    task = tooltidy.plugin.TidyDomain().load(config.task)
    world = ScriptedCell(tooltidy, config.task, config.seed, **cell)
    plugin = plugin or ScriptedPlugin(tooltidy)
    skills = SkillRegistry()
    skills.add(plugin, "scripted")
    assert skills.missing(task.skills, "tooltidy") == []
    runtime = Runtime(domain="tooltidy", task=task, episode=tooltidy.plugin.TidyEpisode(task, world, 0), skills=skills,
                      record=RunRecord(tmp_path / "run", sim_clock=lambda: world.time), options=config.planner,
                      faults=FaultInjector({}, np.random.default_rng(0)))
    tree = build_tree(config, _domains(tooltidy))
    tree.setup(timeout=15, runtime=runtime)
    return config, tree, runtime, plugin


def _tick(tree, runtime: Runtime) -> None:
    """One tick; while a plan is being made (no world step) give the planner the CPU."""
    steps = runtime.world.steps
    tree.tick()
    if runtime.world.steps == steps:
        time.sleep(0.001)


def _tick_to_end(tree, runtime: Runtime, seconds: float = 600.0) -> Status:
    """Tick until the tree ends; ``seconds`` of wall time only guard against a hang (no timing is checked)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        _tick(tree, runtime)
        if tree.root.status in (Status.SUCCESS, Status.FAILURE):
            return tree.root.status
    raise AssertionError("the tree did not finish")


def _events(runtime: Runtime) -> list[dict]:
    return [json.loads(line) for line in runtime.record.events_path.read_text().splitlines()]


def _rounds(events: list[dict]) -> list[list[str]]:
    """The fine actions started after each ``plan`` event (skipped ones included)."""
    out: list[list[str]] = []
    for e in events:
        if e["kind"] == "plan":
            out.append([])
        elif e["kind"] == "action_start" or (e["kind"] == "action_end" and e["status"] == "skipped"):
            out[-1].append(e["action"].split("(")[0] + ("?" if e["kind"] == "action_end" else ""))
    return out


def _complete(runtime: Runtime) -> bool:
    return runtime.episode.progress(runtime.episode.observe().fine).complete


def test_first_ticks_observe_then_plan_without_blocking(tooltidy, tmp_path):
    _, tree, runtime, _ = _run(tooltidy, tmp_path)
    tree.tick()
    observe, plan, execute = tree.root.decorated.decorated.children
    assert observe.status is Status.SUCCESS
    assert plan.status is Status.RUNNING  # the planner thinks in its thread, the tick returned
    assert execute.status is Status.INVALID and runtime.world.steps == 0
    thinking = 1
    while plan.status is Status.RUNNING:
        assert runtime.world.steps == 0 and execute.status is Status.INVALID
        _tick(tree, runtime)
        thinking += 1
    assert thinking > 1  # the plan took more than the first tick, which did not wait for it
    assert plan.status is Status.SUCCESS and execute.status is Status.RUNNING  # on in the same tick
    assert runtime.world.steps == 1 and [str(c) for c in runtime.skills.get("move_f", "tooltidy").calls] == [
        "move_f(rob, view_1)"]


@pytest.mark.parametrize(("name", "stowed", "handed"), [("tidy_4", 4, 0), ("mixed_5", 3, 2)])
def test_a_perceiving_round_then_a_tidying_round_reach_the_goal(tooltidy, tmp_path, name, stowed, handed):
    config, tree, runtime, plugin = _run(tooltidy, tmp_path, name)
    assert _tick_to_end(tree, runtime) is Status.SUCCESS
    assert _complete(runtime) and runtime.replans == 0 and runtime.failures == {}
    events = _events(runtime)
    assert [e["kind"] for e in events if e["kind"] in ("plan", "round", "replan")] == ["plan", "round", "plan"]
    first, second = _rounds(events)
    assert first == ["move_f", "look_f", "move_f", "look_f", "move_f", "look_f"]
    assert [str(c.args[1]) for c in plugin.skills["look_f"].calls] == ["view_1", "view_2", "view_3"]
    assert "look_f" not in second and second.count("pick_up_for_f") == stowed + handed
    assert second.count("stow_f") == stowed and second.count("hand_over_f") == handed
    assert set(runtime.world.where().values()) <= {"stowed", "handed"}
    assert sorted(runtime.episode.context.belief.done.values()) == ["handed"] * handed + ["stowed"] * stowed
    assert runtime.world.steps == 2 * sum(len(r) for r in (first, second))  # two periods per scripted action
    assert _stop_reason(config, runtime, tree, complete=True) == "the goal is reached"


def test_a_tool_slipping_from_the_fingers_is_perceived_again(tooltidy, tmp_path):
    _, tree, runtime, plugin = _run(tooltidy, tmp_path, slips=1)
    assert _tick_to_end(tree, runtime) is Status.SUCCESS
    assert _complete(runtime) and runtime.replans == 1
    events = _events(runtime)
    kinds = [e["kind"] for e in events if e["kind"] in ("plan", "round", "replan")]
    assert kinds == ["plan", "round", "plan", "replan", "plan", "round", "plan"]
    (replan,) = [e for e in events if e["kind"] == "replan"]
    first_pick = str(plugin.skills["pick_up_for_f"].calls[0])
    assert replan["reason"].startswith(f"{first_pick} left the world off plan")
    assert "in_hand_f" in replan["reason"]
    (mismatched,) = [e for e in events if e["kind"] == "observation" and e["mismatches"]]
    assert mismatched["action"] == first_pick and mismatched["held"] is None and mismatched["tools"] == {}
    rounds = _rounds(events)
    assert [r.count("look_f") for r in rounds] == [3, 0, 3, 0]  # perceived again after the slip
    assert rounds[1][-1] == "pick_up_for_f" and rounds[3].count("stow_f") == 4
    assert len(plugin.skills["look_f"].calls) == 6
    assert set(runtime.world.where().values()) == {"stowed"}


def test_a_second_look_that_changes_a_class_is_replanned_with_the_renamed_tool(tooltidy, tmp_path):
    # a cup the task does not name, seen first (so hammer_1) and unsure as a hammer; the true hammer is hammer_2
    _, tree, runtime, plugin = _run(tooltidy, tmp_path, extra=(("cup", (0.60, -0.40, 0.0)),),
                                    looks_like={"extra_1": ("hammer", 0.6)})
    assert _tick_to_end(tree, runtime) is Status.SUCCESS
    assert _complete(runtime) and runtime.replans == 1
    assert [str(c) for c in plugin.skills["identify_f"].calls] == ["identify_f(rob, hammer_1)"]
    belief = runtime.episode.context.belief
    assert runtime.world.seen_as["cup_1"] == "extra_1" and not belief.tools["cup_1"].uncertain
    assert "hammer_1" not in belief.tools and "hammer_1" not in belief.done
    events = _events(runtime)
    (renaming,) = [e for e in events if e["kind"] == "action_end" and e.get("data", {}).get("renamed")]
    assert renaming["data"]["renamed"] == {"hammer_1": "cup_1"}
    (replan,) = [e for e in events if e["kind"] == "replan"]
    assert replan["reason"].startswith("identify_f(rob, hammer_1) left the world off plan")
    assert "expected ('loc_f', 'hammer_1', 'at_hammer_1'), not observed" in replan["reason"]
    picks = [str(c) for c in plugin.skills["pick_up_for_f"].calls]
    assert "pick_up_for_f(rob, hammer_2, stow)" in picks and not any("hammer_1" in c or "cup_1" in c for c in picks)
    assert belief.done["hammer_2"] == "stowed" and runtime.world.tools["extra_1"].where == "bench"  # no task's cup
    assert {t.where for n, t in runtime.world.tools.items() if n != "extra_1"} == {"stowed"}


def test_a_class_the_workbench_lacks_stops_after_the_replan_budget(tooltidy, tmp_path):
    config, tree, runtime, plugin = _run(tooltidy, tmp_path, absent=("brush",))
    assert _tick_to_end(tree, runtime) is Status.FAILURE
    assert runtime.replans == config.max_replans and runtime.plans_failed == config.max_replans + 1
    events = _events(runtime)
    plans = [e for e in events if e["kind"] == "plan"]
    assert [p["status"] for p in plans] == ["solved"] + ["unsatisfiable"] * (config.max_replans + 1)
    assert all("brush" in p["reason"] and "does not hold" in p["reason"] for p in plans[1:])
    assert sum(1 for e in events if e["kind"] == "round") == 1
    assert len(plugin.skills["look_f"].calls) == 3 and plugin.skills["pick_up_for_f"].calls == []
    reached = runtime.episode.progress(runtime.episode.observe().fine)
    status = RunStatus.COMPLETE if reached.complete else (
        RunStatus.ERROR if runtime.internal_errors else RunStatus.INCOMPLETE)  # as run_task decides
    assert status is RunStatus.INCOMPLETE
    reason = _stop_reason(config, runtime, tree, complete=False)
    assert reason.startswith("no plan (unsatisfiable: ") and "brush" in reason
    assert reason.endswith(f"after {config.max_replans} replan(s)")


def test_the_expectation_after_a_renaming_look_is_the_plan_s(tooltidy, tmp_path):
    _, tree, runtime, _ = _run(tooltidy, tmp_path, extra=(("cup", (0.60, -0.40, 0.0)),),
                               looks_like={"extra_1": ("hammer", 0.6)})
    assert _tick_to_end(tree, runtime) is Status.SUCCESS
    (replan,) = [e for e in _events(runtime) if e["kind"] == "replan"]
    assert "('uncertain', 'hammer_1')" not in replan["reason"]  # identify_f removed it from what the plan expects


def test_after_a_slip_the_robot_moves_to_a_view_before_looking(tooltidy, tmp_path):
    _, tree, runtime, _ = _run(tooltidy, tmp_path, slips=1)
    assert _tick_to_end(tree, runtime) is Status.SUCCESS
    assert _rounds(_events(runtime))[2][0] == "move_f"


def test_a_skill_failing_the_same_way_again_stops_the_run_early_saying_why(tooltidy, tmp_path):
    config, tree, runtime, plugin = _run(tooltidy, tmp_path, plugin=ScriptedPlugin(tooltidy, pick_up_for_f=1000))
    assert _tick_to_end(tree, runtime) is Status.FAILURE
    picks = [str(c) for c in plugin.skills["pick_up_for_f"].calls]
    assert len(picks) == REPEATS and len(set(picks)) == 1  # the same call, failing the same way: deterministic
    assert runtime.replans == REPEATS - 1 < config.max_replans  # not ten replans of it
    events = _events(runtime)
    assert sum(1 for e in events if e["kind"] == "plan") == 2 + REPEATS - 1  # no plan made after the last
    reason = _stop_reason(config, runtime, tree, complete=False)
    assert reason.startswith(f"the tree failed; last: stopped replanning, the same failure {REPEATS} times: "
                             f"{picks[0]} failed: scripted failure")
