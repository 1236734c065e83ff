"""A second task domain installed like a third-party one: the joinery-blocks fixture distribution.

``tests/fixtures/joinery-blocks`` is pip-installed (``--no-deps --no-build-isolation
--target``) into a temporary directory once per session; a test that asks for ``blocks``
puts that directory on ``sys.path``, so ``importlib.metadata`` finds its entry points
(``joinery.domains`` and ``joinery.skills``) as it would after ``pip install``. Nothing of
the executive, the registries or the planners is patched; only the tests of broken and
clashing plugins add entry points, as ``test_plugins.py`` does for skills.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from dataclasses import replace
from importlib.metadata import EntryPoint
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from joinery.domains.api import EPISODE_MEMBERS
from joinery.domains.beams.skills.motion import MoveF as BeamMoveF
from joinery.domains.registry import GROUP as DOMAINS
from joinery.domains.registry import DomainRegistry
from joinery.errors import ConfigError, DomainError
from joinery.executive.config import load_task
from joinery.executive.faults import FaultInjector
from joinery.executive.record import EVENTS, PLAN, RunRecord, RunStatus
from joinery.executive.run import check_skills, run_task
from joinery.executive.runtime import Runtime
from joinery.executive.tree import build_tree
from joinery.hookspecs import hookimpl
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import Action, PlanStatus
from joinery.skills.api import SkillCall
from joinery.skills.registry import SkillRegistry
from joinery.skills.sim.settings import SimSettings
from tests.executive.blocks import DISTRIBUTION, SKILLS, STACK, stack_config, with_entry_points

FINE_PLAN = ["move_f(rob, above_left)", "move_f(rob, left_1)", "pick_up_f(rob, a)", "move_f(rob, above_left)",
             "move_f(rob, above_right)", "move_f(rob, right_2)", "putdown_f(rob, a)"]


# -- discovery ---------------------------------------------------------------------------


def test_the_blocks_domain_is_discovered_with_its_distribution(blocks):
    registry = DomainRegistry.discover()
    assert {"domain": "blocks", "plugin": "blocks", "distribution": DISTRIBUTION} in registry.listing()
    assert {"domain": "beams", "plugin": "beams", "distribution": "joinery"} in registry.listing()
    assert registry.load_errors == []
    assert isinstance(registry.get("blocks"), blocks.plugin.BlocksDomain)


def test_its_skills_serve_the_blocks_domain_beside_the_built_in_ones_of_the_same_names(blocks):
    registry = SkillRegistry.discover()
    listed = registry.listing()
    for name in SKILLS:
        assert {"skill": name, "domain": "blocks", "plugin": "blocks", "distribution": DISTRIBUTION} in listed
        assert {"skill": name, "domain": "beams", "plugin": "beams", "distribution": "joinery"} in listed
    assert registry.load_errors == []
    assert isinstance(registry.get("move_f", "blocks"), blocks.skills.MoveF)
    assert isinstance(registry.get("move_f", "beams"), BeamMoveF)
    assert registry.where("pick_up_f", "blocks") == f"plugin blocks ({DISTRIBUTION})"


def test_a_blocks_run_without_the_blocks_skills_is_refused_before_any_work(blocks, tmp_path):
    config = stack_config(tmp_path / "run")
    task = config.load()
    check_skills(config, task, SkillRegistry.discover())
    with pytest.raises(ConfigError, match="domain blocks needs skills that are not installed: "
                                          "move_f, pick_up_f, putdown_f"):
        check_skills(config, task, SkillRegistry.discover(blocked=["blocks"]))  # the beam skills do not serve it
    assert not (tmp_path / "run").exists()


def test_a_domain_plugin_that_fails_to_import_is_reported_by_name(monkeypatch):
    with_entry_points(monkeypatch, EntryPoint("broken_blocks", "joinery_blocks_missing.plugin", DOMAINS))
    registry = DomainRegistry.discover()
    assert len(registry.load_errors) == 1
    message = registry.load_errors[0]
    assert "domain plugin broken_blocks" in message and "joinery_blocks_missing.plugin" in message
    assert "failed to import" in message
    assert "beams" in registry.entries and "broken_blocks" not in registry.plugins


def test_a_task_of_a_domain_whose_plugin_failed_names_the_failure(monkeypatch):
    with_entry_points(monkeypatch, EntryPoint("blocks", "joinery_blocks_missing.plugin", DOMAINS))
    with pytest.raises(ConfigError) as caught:
        load_task(STACK)
    message = str(caught.value)
    assert str(STACK) in message and "unknown domain 'blocks' (installed: beams" in message
    assert "domain plugin blocks (joinery_blocks_missing.plugin" in message and "failed to import" in message


class Registers:
    """An inline plugin registering the given domains."""

    def __init__(self, *domains: object) -> None:
        self.domains = domains

    @hookimpl
    def joinery_register_domains(self, register):
        for domain in self.domains:
            register(domain)


def test_two_domains_with_one_name_are_refused_naming_both_plugins(blocks):
    registry = DomainRegistry()
    registry.add(Registers(blocks.plugin.BlocksDomain()), "first", "dist-one")
    with pytest.raises(DomainError) as caught:
        registry.add(Registers(blocks.plugin.BlocksDomain()), "second", "dist-two")
    message = str(caught.value)
    assert "two domains named blocks" in message and "first (dist-one)" in message and "second (dist-two)" in message
    assert registry.entries["blocks"].plugin == "first" and "second" not in registry.plugins


def _plugin_module(name: str) -> str:
    """The source of a plugin module that registers another plugin's blocks domain called ``name``."""
    return f"""
from joinery.hookspecs import hookimpl
from joinery_blocks.plugin import BlocksDomain


class Other(BlocksDomain):
    name = {name!r}


@hookimpl
def joinery_register_domains(register):
    register(Other())
"""


def test_an_installed_domain_plugin_clashing_by_name_is_left_out_and_reported(blocks, monkeypatch, tmp_path):
    (tmp_path / "other_blocks.py").write_text(_plugin_module("blocks"))
    monkeypatch.syspath_prepend(str(tmp_path))
    with_entry_points(monkeypatch, EntryPoint("blocks_again", "other_blocks", DOMAINS))
    try:
        registry = DomainRegistry.discover()
    finally:
        sys.modules.pop("other_blocks", None)
    assert registry.entries["blocks"].distribution == DISTRIBUTION and registry.entries["blocks"].plugin == "blocks"
    assert type(registry.get("blocks")) is blocks.plugin.BlocksDomain
    assert len(registry.load_errors) == 1
    message = registry.load_errors[0]
    assert message.startswith("domain plugin blocks_again (other_blocks, distribution ?) was left out")
    assert f"two domains named blocks: plugin blocks ({DISTRIBUTION}) and plugin blocks_again (?)" in message
    assert "blocks_again" not in registry.plugins


def test_a_plugin_cannot_replace_a_built_in_domain_whatever_its_entry_point_is_called(blocks, monkeypatch, tmp_path):
    (tmp_path / "impostor.py").write_text(_plugin_module("beams"))  # a third party calling itself beams
    monkeypatch.syspath_prepend(str(tmp_path))
    with_entry_points(monkeypatch, EntryPoint("aaa", "impostor", DOMAINS))  # sorts before beams
    try:
        registry = DomainRegistry.discover()
    finally:
        sys.modules.pop("impostor", None)
    assert registry.entries["beams"].distribution == "joinery" and registry.entries["beams"].plugin == "beams"
    assert type(registry.get("beams")).__module__ == "joinery.domains.beams.plugin"
    [message] = registry.load_errors
    assert message.startswith("domain plugin aaa (impostor, distribution ?) was left out")
    assert "two domains named beams: plugin beams (joinery) and plugin aaa (?)" in message


def _break(monkeypatch, blocks, member: str, owner: str = "BlocksCellTask") -> None:
    """Make the installed blocks domain's task (or episode) raise in ``member`` (a method or a property)."""

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    cls = getattr(blocks.plugin, owner)
    monkeypatch.setattr(cls, member, property(boom) if isinstance(getattr(cls, member), property) else boom)


def test_a_domain_whose_world_cannot_be_built_is_named_with_its_distribution(blocks, monkeypatch, tmp_path, capsys):
    from joinery.executive.cli import main

    _break(monkeypatch, blocks, "start")
    assert main(["run", str(STACK), "--out", str(tmp_path / "run")]) == 3
    err = capsys.readouterr().err
    assert (f"error: domain blocks (plugin blocks, distribution {DISTRIBUTION}): start raised "
            "RuntimeError: boom") in err
    assert "internal error" not in err and "Traceback" not in err and not (tmp_path / "run").exists()


def test_a_task_missing_a_member_is_named_before_any_work(blocks, monkeypatch, tmp_path, capsys):
    from joinery.executive.cli import main

    monkeypatch.delattr(blocks.plugin.BlocksCellTask, "start")
    assert main(["run", str(STACK), "--out", str(tmp_path / "run")]) == 3
    err = capsys.readouterr().err
    assert (f"error: domain blocks (plugin blocks, distribution {DISTRIBUTION}): its task (BlocksCellTask) lacks "
            "start (domains.api.Task)") in err
    assert "internal error" not in err and "Traceback" not in err and not (tmp_path / "run").exists()


def test_an_episode_missing_members_is_named_and_its_world_closed(blocks, monkeypatch, tmp_path, capsys):
    from joinery.executive.cli import main

    started = []

    def start(self, simulation, seed):  # an episode written without EpisodeBase that forgot two members
        episode = blocks.plugin.BlocksEpisode(self, blocks.plugin.BlocksWorld(self.task.cell, simulation, seed), seed)
        started.append(episode)
        return SimpleNamespace(**{m: getattr(episode, m) for m in EPISODE_MEMBERS if m not in ("audit", "needless")})

    monkeypatch.setattr(blocks.plugin.BlocksCellTask, "start", start)
    assert main(["run", str(STACK), "--out", str(tmp_path / "run")]) == 3
    err = capsys.readouterr().err
    assert (f"error: domain blocks (plugin blocks, distribution {DISTRIBUTION}): its episode (SimpleNamespace) "
            "lacks needless, audit (domains.api.Episode)") in err
    assert not (tmp_path / "run").exists()
    with pytest.raises(Exception, match="Not connected to physics server"):
        started[0].world.physics.step()  # closed


def test_a_domain_whose_planning_raises_ends_the_run_in_error_naming_it(blocks, monkeypatch, tmp_path, capsys):
    from joinery.executive.cli import main

    _break(monkeypatch, blocks, "planning", "BlocksEpisode")
    assert main(["run", str(STACK), "--out", str(tmp_path / "run")]) == 3
    err = capsys.readouterr().err
    assert "error: stack ended in error: " in err
    assert (f"the planner raised RuntimeError: boom (planning domain blocks (plugin blocks, distribution "
            f"{DISTRIBUTION}))") in err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "error" and "RuntimeError: boom" in summary["reason"]


def test_a_run_whose_audit_denies_the_goal_it_believes_reached_is_not_complete(blocks, monkeypatch, tmp_path):
    def audit(self):
        return {"truth_complete": False, "contradicts": ["a: believed on b, but on the table"]}

    monkeypatch.setattr(blocks.plugin.BlocksEpisode, "audit", audit)
    summary = run_task(stack_config(tmp_path))
    assert summary.status is RunStatus.INCOMPLETE and summary.completion == 1.0
    assert summary.reason == ("the goal is believed reached, but the simulation's truth disagrees: "
                              "a: believed on b, but on the table")
    assert summary.audit["truth_complete"] is False


def test_a_plugin_registering_no_domain_is_refused_and_nothing_of_it_stays(blocks):
    registry = DomainRegistry()
    with pytest.raises(DomainError, match=r"plugin odd registered .* which is not a domain .it lacks tree, simulation, "
                                          r"read, load \(domains.api.Domain\)"):
        registry.add(Registers(blocks.plugin.BlocksDomain(), type("Nameless", (), {"name": "odd", "keys": ()})()),
                     "odd")
    assert registry.entries == {} and registry.plugins == {}


# -- the task file -----------------------------------------------------------------------


def test_the_stack_task_file_loads(blocks, tmp_path):
    config = stack_config(tmp_path)
    assert config.domain == "blocks" and config.name == "stack" and config.seed == 0
    assert config.simulation.gif is False and config.output == tmp_path
    cell = config.task.cell
    assert cell.start == (("a", "left"), ("b", "right")) and cell.tower == ("b", "a")
    assert dict(cell.spots) == {"left": (0.45, -0.15), "right": (0.45, 0.15)}
    assert config.as_dict()["task"] == {"spots": {"left": [0.45, -0.15], "right": [0.45, 0.15]},
                                        "blocks": {"a": "left", "b": "right"}, "tower": ["b", "a"],
                                        "block_size": 0.05, "home": [0.2, 0.0]}
    task = config.load()
    assert task.name == "tower_b_a" and task.skills == frozenset(SKILLS)
    assert load_task(STACK).output == Path("runs/tower_b_a")


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text("domain: blocks\n" + text)
    return path


def test_wrong_types_in_a_blocks_task_are_named_by_key(blocks, tmp_path):
    path = write(tmp_path, "spots: {left: [0.4, oops]}\nblocks: {a: left}\ntower: []\nblock_size: -1\n"
                           "towers: [a]\n")
    with pytest.raises(ConfigError) as caught:
        load_task(path)
    problems = caught.value.problems
    assert any(p.startswith("unknown key towers (did you mean tower?)") for p in problems)
    assert any("key spots.left" in p for p in problems)
    assert any("key tower" in p for p in problems)
    assert any("key block_size" in p for p in problems)


def test_every_problem_of_a_blocks_cell_at_once(blocks, tmp_path):
    path = write(tmp_path, "spots: {left: [0.4, 0.0], Right: [0.4, 0.2], near: [0.42, 0.0]}\n"
                           "blocks: {a: left, b: middle, c: left, home: near}\ntower: [a, b]\n")
    with pytest.raises(ConfigError) as caught:
        load_task(path)
    problems = caught.value.problems
    assert str(path) in str(caught.value)
    assert "name 'Right': expected a lower-case letter, then letters, digits or underscores" in problems
    assert "name home: reserved (the robot, its home and astray blocks)" in problems
    assert "key blocks.b: unknown spot 'middle' (spots: left, Right, near)" in problems
    assert "key blocks: a, c all start on left (one block per spot)" in problems
    assert any(p.startswith("key tower: must list every block once") for p in problems)
    assert "key spots: left and near are closer than two block sizes" in problems


# -- planning ----------------------------------------------------------------------------


@pytest.mark.parametrize("layers", [3, 2])
def test_the_stack_task_plans_with_the_general_robot_domain(blocks, tmp_path, layers):
    planning = stack_config(tmp_path).load().planning
    result = plan_task(planning, PlanOptions(layers=layers))  # validated by replay
    assert result.status is PlanStatus.SOLVED
    assert [str(a) for a in result.abstract] == (["stack(a)"] if layers == 3 else [])
    assert [str(a) for a in result.coarse] == ["move(rob, left)", "pick_up(rob, a)", "move(rob, right)",
                                               "putdown(rob, a)"]
    assert [str(a) for a in result.fine] == FINE_PLAN


def test_the_coarse_and_fine_layers_load_the_shared_robot_domain(blocks):
    shared = Path(importlib.import_module("joinery.domains").__file__).resolve().parent
    assert shared / "robot/coarse.lp" in blocks.planning.COARSE
    assert shared / "robot/fine.lp" in blocks.planning.FINE
    assert all(p.suffix == ".lp" and p.is_file() for p in (*blocks.planning.ABSTRACT, *blocks.planning.COARSE,
                                                            *blocks.planning.FINE))


def test_a_three_block_tower_plans_bottom_first(blocks):
    cell = blocks.cell.Cell((("left", (0.45, -0.15)), ("mid", (0.45, 0.0)), ("right", (0.45, 0.15))),
                            (("a", "left"), ("b", "mid"), ("c", "right")), ("c", "b", "a"))
    result = plan_task(blocks.planning.BlocksTask(cell))
    assert result.status is PlanStatus.SOLVED
    assert [str(a) for a in result.abstract] == ["stack(b)", "stack(a)"]
    assert [str(a) for a in result.fine if a.name == "putdown_f"] == ["putdown_f(rob, b)", "putdown_f(rob, a)"]
    assert "move_f(rob, right_3)" in [str(a) for a in result.fine]


def test_the_transition_systems_project_and_refuse_what_piles_forbid(blocks, tmp_path):
    planning = stack_config(tmp_path).load().planning
    fine, coarse = planning.fine_system, planning.coarse_system
    start = planning.fine_initial()
    assert planning.coarse_initial() == frozenset({("loc", "rob", "home"), ("loc", "a", "left"),
                                                   ("loc", "b", "right"), ("in_assembly", "b")})
    holding = start - {("loc_f", "rob", "above_home"), ("loc_f", "a", "left_1")} | {
        ("loc_f", "rob", "above_left"), ("loc_f", "a", "above_left"), ("in_hand_f", "rob", "a")}

    def act(name: str, arg: str) -> Action:
        return Action(1, name, ("rob", arg))

    assert fine.check(start, act("move_f", "left_1")) == "left_1 is not next to above_home"
    assert fine.check(start, act("pick_up_f", "a")) == "a is not at above_home"
    assert fine.check(holding, act("putdown_f", "a")) == "a may not rest at above_left"
    down = fine.apply(holding, act("move_f", "left_2"))
    assert fine.check(down, act("putdown_f", "a")) == "nothing to put a on at left_2"
    over = fine.apply(fine.apply(holding, act("move_f", "above_right")), act("move_f", "right_2"))
    stacked = fine.apply(over, act("putdown_f", "a"))
    assert fine.project(stacked) == frozenset({("loc", "rob", "right"), ("loc", "a", "right"), ("loc", "b", "right"),
                                               ("on", "a", "b"), ("in_assembly", "b"), ("in_assembly", "a")})
    assert fine.check(stacked, act("pick_up_f", "b")) == "b is not at right_2"
    assert fine.check(fine.apply(stacked, act("move_f", "above_right")), act("move_f", "right_1")) == \
        "blocks above right_1: a"
    assert coarse.check(fine.project(stacked), act("pick_up", "b")) == "b is covered"
    assert coarse.check(fine.project(holding), act("putdown", "a")) is None
    assert coarse.check(planning.coarse_initial() | {("in_hand", "rob", "a")}, act("putdown", "a")) == \
        "blocks rest only on spots, not at home"


# -- the world and the skills ------------------------------------------------------------


@pytest.fixture
def cell_task(blocks, tmp_path):
    return stack_config(tmp_path).load()


@pytest.fixture
def episode(cell_task):
    episode = cell_task.start(SimSettings(gif=False), seed=0)
    yield episode
    episode.close()


@pytest.fixture
def world(episode):
    return episode.world


def drive(episode, *actions: str):
    """Run fine actions ``name(rob, arg)`` one after another through the fixture's skills; their outcomes."""
    context = episode.skill_context
    registry = SkillRegistry.discover()
    outcomes = []
    for text in actions:
        name, args = text.rstrip(")").split("(")
        call = SkillCall(name, tuple(a.strip() for a in args.split(",")))
        outcomes.append(context.run(registry.get(name, "blocks"), call))
    return outcomes


def test_the_world_starts_as_the_task_says(cell_task, episode, world):
    assert episode.observe().fine == cell_task.planning.fine_initial()
    assert world.time == 0.0 and world.held() is None
    assert world.capture(32, 24).shape == (24, 32, 3)


def test_a_pick_away_from_the_block_fails_and_holds_nothing(cell_task, episode, world):
    outcome, = drive(episode, "pick_up_f(rob, a)")
    assert not outcome.success and "mm from the top of a" in outcome.message
    assert world.held() is None


def test_a_block_let_go_above_an_empty_level_falls_to_the_table(cell_task, episode, world):
    *outcomes, last = drive(episode, "move_f(rob, above_left)", "move_f(rob, left_1)", "pick_up_f(rob, a)",
                            "move_f(rob, above_left)", "move_f(rob, left_2)", "putdown_f(rob, a)")
    assert all(o.success for o in outcomes)
    assert not last.success and "came to rest 50" in last.message
    assert ("loc_f", "a", "left_1") in episode.observe().fine


def test_the_skills_stack_a_on_b_physically(cell_task, episode, world):
    outcomes = drive(episode, *FINE_PLAN)
    assert all(o.success for o in outcomes), [o.message for o in outcomes]
    assert_a_rests_on_b(world)


def assert_a_rests_on_b(world) -> None:
    size = world.cell.size
    a, b = world.pose("a").position, world.pose("b").position
    assert np.linalg.norm((a - b)[:2]) < 0.003
    assert abs(a[2] - b[2] - size) < 0.002 and abs(b[2] - size / 2) < 0.002
    assert np.linalg.norm(b[:2] - np.array(world.cell.spot_xy("right"))) < 0.01
    assert world.speed("a") < 0.01 and world.speed("b") < 0.01 and world.held() is None
    assert max(abs(v) for v in world.pose("a").rotation[6:9]) > 0.999  # flat on a face


# -- execution ---------------------------------------------------------------------------


def events(directory: Path) -> list[dict]:
    """The run's events without wall-clock figures."""
    lines = [json.loads(line) for line in (directory / EVENTS).read_text().splitlines()]
    for event in lines:
        event.pop("t_wall")
        event.pop("seconds", None)
    return lines


def test_run_task_stacks_the_blocks_and_repeats_for_a_seed(blocks, tmp_path):
    summaries = [run_task(stack_config(tmp_path / name)) for name in ("first", "second")]
    summary = summaries[0]
    assert summary.status is RunStatus.COMPLETE and summary.completion == 1.0
    assert dict(summary.counts) == {"blocks_stacked": 2, "blocks_total": 2}
    assert summary.actions_executed == 7 and summary.replans == 0
    record = events(tmp_path / "first")
    observations = [e for e in record if e["kind"] == "observation"]
    assert [e["action"] for e in observations] == FINE_PLAN
    assert all(e["mismatches"] == [] for e in observations)
    assert observations[-1]["tower"] == ["b", "a"] and observations[-1]["held"] is None
    assert [e["message"] for e in record if e["kind"] == "status"] == ["start", "complete"]
    plan = json.loads((tmp_path / "first" / PLAN).read_text())
    assert [f"{a['action']}({', '.join(a['args'])})" for a in plan["fine"]] == FINE_PLAN
    assert record == events(tmp_path / "second")
    assert replace(summaries[1], wall_seconds=0.0) == replace(summary, wall_seconds=0.0)


def test_a_block_that_slips_out_of_the_gripper_is_picked_again_after_replanning(blocks, tmp_path):
    replanned = 0
    for seed in range(4):
        summary = run_task(stack_config(tmp_path / str(seed), seed=seed, faults={"pick_up_f": 0.5}))
        record = events(tmp_path / str(seed))
        faults = [e for e in record if e["kind"] == "fault"]
        assert summary.status is RunStatus.COMPLETE and summary.completion == 1.0
        assert summary.replans == len(faults) == len([e for e in record if e["kind"] == "replan"])
        assert all(e["message"] == "a slipped out of the gripper after pick_up_f(rob, a)" for e in faults)
        assert summary.actions_executed == 7 + len(faults)
        replanned += bool(faults)
    assert replanned  # the seeds draw slips


def test_the_tree_ticks_through_its_statuses_to_a_stacked_tower(blocks, tmp_path):
    config = stack_config(tmp_path)
    task = config.load()
    episode = task.start(config.simulation, config.seed)
    world = episode.world
    record = RunRecord(tmp_path, sim_clock=lambda: world.time)
    runtime = Runtime(domain=config.domain, task=task, episode=episode, skills=SkillRegistry.discover(),
                      record=record, options=config.planner, faults=FaultInjector({}, np.random.default_rng(0)))
    tree = build_tree(config)
    try:
        tree.setup(timeout=15, runtime=runtime)
        nodes = {n.name: n for n in tree.root.iterate()}
        seen: dict[str, list[Status]] = {name: [] for name in ("Replan", "Observe", "Plan", "Execute")}
        for _ in range(20_000):
            steps = world.steps
            tree.tick()
            for name, statuses in seen.items():
                if not statuses or statuses[-1] is not nodes[name].status:
                    statuses.append(nodes[name].status)
            if tree.root.status is not Status.RUNNING:
                break
            if world.steps == steps:
                time.sleep(0.002)  # the planner thinks in its thread
        assert seen["Replan"] == [Status.RUNNING, Status.SUCCESS]
        assert seen["Observe"] == [Status.SUCCESS]
        assert seen["Plan"] in ([Status.RUNNING, Status.SUCCESS], [Status.SUCCESS])
        assert seen["Execute"] == [Status.INVALID, Status.RUNNING, Status.SUCCESS]
        assert episode.progress(episode.observe().fine).complete
        assert_a_rests_on_b(world)
        assert runtime.actions_executed == 7 and runtime.replans == 0
    finally:
        tree.shutdown()
        record.close()
        world.close()
    assert isinstance(tree.root, py_trees.decorators.Retry)
