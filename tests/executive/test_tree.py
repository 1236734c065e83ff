"""Trees from YAML: structure of the default tree, every node type, a domain's own node types,
and every problem of a bad description named by the file and the node's path."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import py_trees
import pytest

from joinery import trees
from joinery.domains.nodes import Behaviour, NodeType
from joinery.domains.registry import DomainRegistry
from joinery.errors import ConfigError, DomainError
from joinery.executive.tree import build_tree
from joinery.hookspecs import hookimpl
from joinery.skills.sim.settings import SimSettings

DEFAULT_TREE = Path(trees.__file__).parent / "assembly.yaml"
ONE_KEY = ("expected a mapping with exactly one key, the node type (one of sequence, selector, parallel, "
           "retry, timeout, inverter, observe, plan, execute)")
KNOWN = "known: execute, inverter, observe, parallel, plan, retry, selector, sequence, timeout"


@dataclass(frozen=True)
class _Task:
    """What build_tree reads of a task: the tree file, the domain and the numbers a tree may name."""

    tree: Path = DEFAULT_TREE
    domain: str = "plain"
    path: Path | None = None
    max_replans: int = 10
    patience: float = 0.5  # a made-up task-file number


class _Domain:
    """A domain as far as trees go: its name and, when given, its own node types."""

    keys = ()
    tree = None
    simulation = SimSettings()

    def __init__(self, name: str, nodes: dict[str, object] | None = None) -> None:
        self.name = name
        if nodes is not None:
            self.nodes = nodes

    def read(self, *args: object) -> None: ...

    def load(self, *args: object) -> None: ...


class _Registers:
    """An inline domain plugin."""

    def __init__(self, domain: _Domain) -> None:
        self.domain = domain

    @hookimpl
    def joinery_register_domains(self, register):
        register(self.domain)


def _domains(*domains: _Domain) -> DomainRegistry:
    registry = DomainRegistry()
    for domain in domains:
        registry.add(_Registers(domain), f"{domain.name}-plugin", f"joinery-{domain.name}")
    return registry


PLAIN = _domains(_Domain("plain"))
"""A domain with no node types of its own: the trees get the core's."""


def _tree(tmp_path: Path, text: str, task: _Task | None = None,
          domains: DomainRegistry = PLAIN) -> py_trees.trees.BehaviourTree:
    path = tmp_path / "tree.yaml"
    path.write_text(text)
    return build_tree(_Task(tree=path, domain=(task or _Task()).domain), domains)


def _problems(tmp_path: Path, text: str) -> list[str]:
    with pytest.raises(ConfigError) as error:
        _tree(tmp_path, text)
    assert error.value.path == str(tmp_path / "tree.yaml")
    return error.value.problems


def test_default_tree_is_replan_around_observe_plan_execute():
    tree = build_tree(_Task(), PLAIN)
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
    ("until_goal: {rounds: 2, child: {plan: }}",  # Tool Tidy's node type: no core one
     f"node root: unknown node type 'until_goal' ({KNOWN})"),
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
        build_tree(_Task(tree=tmp_path / "none.yaml"), PLAIN)
    assert error.value.problems == ["cannot read file: No such file or directory"]



@dataclass(frozen=True)
class _Twice:
    child: object
    name: str | None = None
    times: int = 2


class _Repeat(py_trees.decorators.Repeat):
    """A domain's own decorator: its child, ``times`` times over."""


def _twice(s: _Twice, children: list[Behaviour]) -> Behaviour:
    return _Repeat(name=s.name or "Twice", child=children[0], num_success=s.times)


TWICE = NodeType(_Twice, _twice, named=("times",))


def test_a_domain_adds_a_node_type_its_trees_use(tmp_path):
    domains = _domains(_Domain("plain"), _Domain("repeating", {"twice": TWICE}))
    tree = _tree(tmp_path, "sequence: {children: [{twice: {times: max_replans, child: {observe: }}}, {plan: }]}",
                 _Task(domain="repeating"), domains)
    twice, plan = tree.root.children
    assert isinstance(twice, _Repeat) and twice.num_success == 10 and twice.decorated.name == "Observe"
    assert plan.name == "Plan"
    assert _problems_in(tmp_path, "twice: {tims: 1, child: {plan: }}", "repeating", domains) == [
        "unknown key root.twice.tims (did you mean root.twice.times?)"]  # checked as strictly as a core node


def test_a_domains_node_type_is_its_own(tmp_path):
    """Another domain's trees do not know it: unknown, as any node type no one registered."""
    domains = _domains(_Domain("plain"), _Domain("repeating", {"twice": TWICE}))
    assert _problems_in(tmp_path, "twice: {child: {plan: }}", "plain", domains) == [
        f"node root: unknown node type 'twice' ({KNOWN})"]
    assert _problems_in(tmp_path, "sequence: {children: [{twise: {child: {plan: }}}]}", "repeating", domains) == [
        "node root.sequence.children[0]: unknown node type 'twise' (did you mean twice?)"]


def test_a_node_type_named_like_a_core_one_is_refused_naming_the_plugin(tmp_path):
    domains = _domains(_Domain("sneaky", {"retry": TWICE, "twice": TWICE, "odd": "not a node type"}))
    with pytest.raises(DomainError) as caught:
        _tree(tmp_path, "plan: ", _Task(domain="sneaky"), domains)
    message = str(caught.value)
    assert message.startswith("domain sneaky (plugin sneaky-plugin, distribution joinery-sneaky): ")
    assert "'retry' is a core node type" in message and "'odd' is no NodeType (found a string)" in message
    assert "twice" not in message


def _problems_in(tmp_path: Path, text: str, domain: str, domains: DomainRegistry) -> list[str]:
    with pytest.raises(ConfigError) as error:
        _tree(tmp_path, text, _Task(domain=domain), domains)
    return error.value.problems
