"""Tool Tidy's tree node ``until_goal`` (``rounds.py``): registered by the domain for its trees,
checked as strictly as a core node, and ticked through its rounds on a scripted task."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import py_trees
import pytest

from joinery.domains.api import Progress
from joinery.domains.registry import DomainRegistry
from joinery.errors import ConfigError
from joinery.executive.config import load_task
from joinery.executive.tree import CORE, build_tree

from .conftest import TASKS


@dataclass(frozen=True)
class _Task:
    """What build_tree reads of a task: the tree file, the domain and the numbers a tree may name."""

    tree: Path
    domain: str = "tooltidy"
    path: Path | None = None
    max_replans: int = 10


def _domains(tooltidy) -> DomainRegistry:
    domains = DomainRegistry()
    domains.add(tooltidy.plugin, "tooltidy")
    return domains


def _tree(tooltidy, tmp_path: Path, text: str) -> py_trees.trees.BehaviourTree:
    path = tmp_path / "tree.yaml"
    path.write_text(text)
    return build_tree(_Task(tree=path), _domains(tooltidy))


def test_the_domain_registers_until_goal_beside_the_core_node_types(tooltidy):
    assert set(tooltidy.plugin.TidyDomain().nodes) == {"until_goal"}
    assert "until_goal" not in CORE


def test_the_domains_tree_is_retry_around_until_goal(tooltidy):
    config = load_task(TASKS / "tidy_4.yaml", domains=_domains(tooltidy))
    root = build_tree(config, _domains(tooltidy)).root
    assert isinstance(root, py_trees.decorators.Retry) and root.num_failures == config.max_replans + 1
    rounds = root.decorated
    assert isinstance(rounds, tooltidy.rounds.UntilGoal) and (rounds.name, rounds.rounds) == ("Rounds", 4)
    assert [c.name for c in rounds.decorated.children] == ["Observe", "Plan", "Execute"]


def test_rounds_may_name_a_number_of_the_task_file(tooltidy, tmp_path):
    assert _tree(tooltidy, tmp_path, "until_goal: {rounds: max_replans, child: {plan: }}").root.rounds == 10


@pytest.mark.parametrize(("yaml_text", "problem"), [
    ("until_goal: {rounds: 0, child: {plan: }}", "key root.until_goal.rounds: expected an integer at least 1, found 0"),
    ("until_goal: {rounds: 2}", "key root.until_goal.child is missing"),
    ("until_goal: {round: 2, child: {plan: }}",
     "unknown key root.until_goal.round (did you mean root.until_goal.rounds?)"),
    ("until_goal: {child: {untill_goal: {child: {plan: }}}}",
     "node root.until_goal.child: unknown node type 'untill_goal' (did you mean until_goal?)"),
])
def test_bad_until_goal_nodes_name_the_file_and_the_node(tooltidy, tmp_path, yaml_text, problem):
    with pytest.raises(ConfigError) as error:
        _tree(tooltidy, tmp_path, yaml_text)
    assert error.value.path == str(tmp_path / "tree.yaml")
    assert error.value.problems == [problem]


@dataclass
class _Learning:
    """An episode whose goal is reached after ``needed`` observations that follow a success (scripted)."""

    needed: int
    observed: int = 0

    def observe(self) -> SimpleNamespace:
        self.observed += 1
        return SimpleNamespace(fine=frozenset())

    def progress(self, state: object) -> Progress:
        return Progress(1.0 if self.observed >= self.needed else 0.0, self.observed >= self.needed)


def _rounds(tooltidy, tmp_path: Path, episode: _Learning,
            rounds: int) -> tuple[py_trees.trees.BehaviourTree, SimpleNamespace]:
    tree = _tree(tooltidy, tmp_path, f"until_goal: {{name: Rounds, rounds: {rounds}, child: {{sequence: "
                                     f"{{children: [{{observe: }}]}}}}}}")
    events: list[tuple[str, dict]] = []
    runtime = SimpleNamespace(episode=episode, world=None, event=lambda kind, **f: events.append((kind, f)),
                              progress=lambda text: None, events=events,
                              failed=lambda why: events.append(("failed", {"why": why})))
    tree.setup(runtime=runtime)
    return tree, runtime


def test_until_goal_runs_its_child_again_until_the_goal_is_reached(tooltidy, tmp_path):
    task = _Learning(needed=4)  # the child observes once per round, UntilGoal once after each success
    tree, runtime = _rounds(tooltidy, tmp_path, task, rounds=3)
    statuses = []
    for _ in range(4):
        tree.tick()
        statuses.append(tree.root.status)
    assert statuses[:2] == [py_trees.common.Status.RUNNING, py_trees.common.Status.SUCCESS]
    assert [kind for kind, _ in runtime.events] == ["round"]
    assert runtime.events[0][1]["number"] == 2


def test_until_goal_fails_after_its_rounds(tooltidy, tmp_path):
    tree, runtime = _rounds(tooltidy, tmp_path, _Learning(needed=100), rounds=2)
    for _ in range(2):
        tree.tick()
    assert tree.root.status is py_trees.common.Status.FAILURE
    assert [kind for kind, _ in runtime.events] == ["round", "failed"]
    assert "after 2 rounds" in runtime.events[-1][1]["why"]
