"""Trees from YAML: structure of the default tree, every node type, and every problem of a bad
description named by the file and the node's path."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import py_trees
import pytest

from joinery import trees
from joinery.domains.api import Progress
from joinery.errors import ConfigError
from joinery.executive.tree import build_tree

DEFAULT_TREE = Path(trees.__file__).parent / "assembly.yaml"
ONE_KEY = ("expected a mapping with exactly one key, the node type (one of sequence, selector, parallel, "
           "retry, timeout, inverter, until_goal, observe, plan, execute)")
KNOWN = "known: execute, inverter, observe, parallel, plan, retry, selector, sequence, timeout, until_goal"


@dataclass(frozen=True)
class _Task:
    """What build_tree reads of a task: the tree file and the numbers a tree may name."""

    tree: Path = DEFAULT_TREE
    path: Path | None = None
    max_replans: int = 10
    patience: float = 0.5  # a made-up task-file number


def _tree(tmp_path: Path, text: str) -> py_trees.trees.BehaviourTree:
    path = tmp_path / "tree.yaml"
    path.write_text(text)
    return build_tree(_Task(tree=path))


def _problems(tmp_path: Path, text: str) -> list[str]:
    with pytest.raises(ConfigError) as error:
        _tree(tmp_path, text)
    assert error.value.path == str(tmp_path / "tree.yaml")
    return error.value.problems


def test_default_tree_is_replan_around_observe_plan_execute():
    tree = build_tree(_Task())
    root = tree.root
    assert isinstance(root, py_trees.decorators.Retry)
    assert root.num_failures == _Task().max_replans + 1
    sequence = root.decorated
    assert isinstance(sequence, py_trees.composites.Sequence)
    assert sequence.memory is True
    assert [c.name for c in sequence.children] == ["Observe", "Plan", "Execute"]
    text = py_trees.display.unicode_tree(root)
    assert "Replan" in text and "Execute" in text


def test_every_node_type_with_its_settings(tmp_path):
    tree = _tree(tmp_path, """
selector:
  name: Either
  memory: false
  children:
    - timeout: {seconds: 2, child: {observe: {name: Look}}}
    - parallel:
        policy: success_on_one
        children: [{plan: }, {inverter: {child: {execute: {}}}}]
    - retry: {attempts: 0, child: {plan: {}}}
""")
    root = tree.root
    assert isinstance(root, py_trees.composites.Selector) and root.name == "Either" and root.memory is False
    timeout, parallel, retry = root.children
    assert isinstance(timeout, py_trees.decorators.Timeout) and timeout.duration == 2.0
    assert timeout.decorated.name == "Look"
    assert isinstance(parallel.policy, py_trees.common.ParallelPolicy.SuccessOnOne)
    assert [c.name for c in parallel.children] == ["Plan", "Inverter"]
    assert parallel.children[1].decorated.name == "Execute"
    assert retry.num_failures == 1


def test_a_setting_may_name_a_number_of_the_task_file(tmp_path):
    tree = _tree(tmp_path, "timeout: {seconds: patience, child: {retry: {attempts: max_replans, child: {plan: }}}}")
    assert tree.root.duration == 0.5
    assert tree.root.decorated.num_failures == 11


@pytest.mark.parametrize(("yaml_text", "problem"), [
    ("sequence: {children: [{dance: {}}]}",
     f"node root.sequence.children[0]: unknown node type 'dance' ({KNOWN})"),
    ("sequence: {children: [{sequnce: {}}]}",
     "node root.sequence.children[0]: unknown node type 'sequnce' (did you mean sequence?)"),
    ("sequence: {children: []}", "key root.sequence.children: expected a non-empty list, found an empty list"),
    ("sequence:", "key root.sequence.children is missing"),
    ("retry: {attempts: 2}", "key root.retry.child is missing"),
    ("retry: {attempts: -1, child: {plan: {}}}",
     "key root.retry.attempts: expected an integer at least 0, found -1"),
    ("retry: {attempts: many, child: {plan: {}}}",
     "key root.retry.attempts: expected an integer, found a string ('many')"),
    ("retry: {attempts: 1.5, child: {plan: {}}}", "key root.retry.attempts: expected an integer, found a number (1.5)"),
    ("timeout: {child: {plan: {}}}", "key root.timeout.seconds is missing"),
    ("timeout: {seconds: 0, child: {plan: {}}}", "key root.timeout.seconds: expected a number greater than 0, found 0"),
    ("timeout: {seconds: true, child: {plan: {}}}",
     "key root.timeout.seconds: expected a number, found a boolean (True)"),
    ("sequence: {memory: 'yes', children: [{plan: }]}",
     "key root.sequence.memory: expected a boolean, found a string ('yes')"),
    ("until_goal: {rounds: 0, child: {plan: }}",
     "key root.until_goal.rounds: expected an integer at least 1, found 0"),
    ("plan: {name: 3}", "key root.plan.name: expected a string, found an integer (3)"),
    ("plan: {nme: Plan}", "unknown key root.plan.nme (did you mean root.plan.name?)"),
    ("parallel: {policy: all, children: [{plan: }]}",
     "key root.parallel.policy: expected 'success_on_all' or 'success_on_one', found 'all'"),
    ("sequence: {children: {plan: }}", "key root.sequence.children: expected a list, found a mapping ({'plan': None})"),
    ("sequence: [1, 2]", "key root.sequence: expected a mapping, found a list ([1, 2])"),
    ("[1, 2]", f"node root: {ONE_KEY}, found a list ([1, 2])"),
    ("", f"node root: {ONE_KEY}, found null (None)"),
])
def test_bad_tree_descriptions_name_the_file_and_the_node(tmp_path, yaml_text, problem):
    assert _problems(tmp_path, yaml_text) == [problem]


def test_every_problem_of_every_node_at_once(tmp_path):
    problems = _problems(tmp_path, """
retry:
  attempts: -1
  child:
    sequence:
      children:
        - observe: {name: Observe}
        - [plan]
        - 3
        - execute: {name: Execute, memory: true}
        - timeout: {seconds: -2, child: plan}
""")
    node = "root.retry.child.sequence.children"
    assert problems == [
        "key root.retry.attempts: expected an integer at least 0, found -1",
        f"node {node}[1]: {ONE_KEY}, found a list (['plan'])",
        f"node {node}[2]: {ONE_KEY}, found an integer (3)",
        f"unknown key {node}[3].execute.memory (known keys: name)",
        f"key {node}[4].timeout.seconds: expected a number greater than 0, found -2",
        f"node {node}[4].timeout.child: {ONE_KEY}, found a string ('plan')",
    ]


def test_a_mapping_with_two_node_types(tmp_path):
    assert _problems(tmp_path, "sequence: {children: [{plan: , execute: }]}") == [
        f"node root.sequence.children[0]: {ONE_KEY}, found a mapping with 2 keys (plan, execute)"]


def test_tree_file_with_a_key_given_twice_or_bad_syntax(tmp_path):
    assert _problems(tmp_path, "retry:\n  attempts: 1\n  attempts: 2\n  child: {plan: }\n") == [
        "line 3: key attempts given twice (first on line 2)"]
    assert _problems(tmp_path, "retry: {attempts: 1\n")[0].startswith("line 2, column 1: YAML syntax error")


def test_missing_tree_file(tmp_path):
    with pytest.raises(ConfigError) as error:
        build_tree(_Task(tree=tmp_path / "none.yaml"))
    assert error.value.problems == ["cannot read file: No such file or directory"]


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


def _rounds(tmp_path: Path, episode: _Learning, rounds: int) -> tuple[py_trees.trees.BehaviourTree, SimpleNamespace]:
    tree = _tree(tmp_path, f"until_goal: {{name: Rounds, rounds: {rounds}, child: {{sequence: {{children: "
                           f"[{{observe: }}]}}}}}}")
    events: list[tuple[str, dict]] = []
    runtime = SimpleNamespace(episode=episode, world=None, event=lambda kind, **f: events.append((kind, f)),
                              progress=lambda text: None, events=events,
                              failed=lambda why: events.append(("failed", {"why": why})))
    tree.setup(runtime=runtime)
    return tree, runtime


def test_until_goal_runs_its_child_again_until_the_goal_is_reached(tmp_path):
    task = _Learning(needed=4)  # the child observes once per round, UntilGoal once after each success
    tree, runtime = _rounds(tmp_path, task, rounds=3)
    statuses = []
    for _ in range(4):
        tree.tick()
        statuses.append(tree.root.status)
    assert statuses[:2] == [py_trees.common.Status.RUNNING, py_trees.common.Status.SUCCESS]
    assert [kind for kind, _ in runtime.events] == ["round"]
    assert runtime.events[0][1]["number"] == 2


def test_until_goal_fails_after_its_rounds(tmp_path):
    tree, runtime = _rounds(tmp_path, _Learning(needed=100), rounds=2)
    for _ in range(2):
        tree.tick()
    assert tree.root.status is py_trees.common.Status.FAILURE
    assert [kind for kind, _ in runtime.events] == ["round", "failed"]
    assert "after 2 rounds" in runtime.events[-1][1]["why"]
