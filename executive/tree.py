"""Behaviour trees from YAML descriptions (trees/*.yaml), built by factory functions.

A node is a one-key mapping ``{type: {settings}}`` (empty settings may be left out:
``plan:``). Composites: ``sequence`` and ``selector`` (``name``, ``memory``: a
boolean, default true; ``children``: a non-empty list of nodes), ``parallel``
(``name``, ``policy``: success_on_all | success_on_one, ``children``). Decorators:
``retry`` (``name``, ``attempts``: an integer >= 0, failures retried; ``child``),
``timeout`` (``name``, ``seconds`` > 0; ``child``), ``inverter`` (``name``,
``child``), ``until_goal`` (``name``, ``rounds``: an integer >= 1; ``child``: run again
while it succeeds short of the task's goal, see ``behaviours.UntilGoal``). Behaviours:
``observe``, ``plan``, ``execute`` (``name``). ``attempts``, ``seconds`` and ``rounds``
may name a number of the task file (``attempts: max_replans``).

A tree file is checked as strictly as a task file: every problem of every node (an
unknown key, a wrong type, a node that is no one-key mapping) is reported at once in
one ``ConfigError`` that names the file and the node's path, e.g.
``root.retry.child.sequence.children[1]``.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import py_trees
from annotated_types import Ge, Gt, MinLen

from joinery.errors import ConfigError
from joinery.settings import kind, parse, read_yaml

from . import behaviours

if TYPE_CHECKING:
    from .config import TaskConfig

Behaviour = py_trees.behaviour.Behaviour
Nodes = Annotated[tuple[object, ...], MinLen(1)]


@dataclass(frozen=True)
class _Leaf:
    name: str | None = None


@dataclass(frozen=True)
class _Composite:
    children: Nodes
    name: str | None = None
    memory: bool = True


@dataclass(frozen=True)
class _Parallel:
    children: Nodes
    name: str | None = None
    policy: Literal["success_on_all", "success_on_one"] = "success_on_all"


@dataclass(frozen=True)
class _Decorator:
    child: object
    name: str | None = None


@dataclass(frozen=True)
class _Retry:
    child: object
    name: str | None = None
    attempts: Annotated[int, Ge(0)] = 1
    """Failures retried: the child runs at most ``attempts + 1`` times."""


@dataclass(frozen=True)
class _UntilGoal:
    child: object
    name: str | None = None
    rounds: Annotated[int, Ge(1)] = 3


@dataclass(frozen=True)
class _Timeout:
    child: object
    seconds: Annotated[float, Gt(0)]
    name: str | None = None


def _sequence(s: _Composite, children: list[Behaviour]) -> Behaviour:
    return py_trees.composites.Sequence(name=s.name or "Sequence", memory=s.memory, children=children)


def _selector(s: _Composite, children: list[Behaviour]) -> Behaviour:
    return py_trees.composites.Selector(name=s.name or "Selector", memory=s.memory, children=children)


def _parallel(s: _Parallel, children: list[Behaviour]) -> Behaviour:
    policy = {"success_on_all": py_trees.common.ParallelPolicy.SuccessOnAll,
              "success_on_one": py_trees.common.ParallelPolicy.SuccessOnOne}[s.policy]()
    return py_trees.composites.Parallel(name=s.name or "Parallel", policy=policy, children=children)


def _retry(s: _Retry, children: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Retry(name=s.name or "Retry", child=children[0], num_failures=s.attempts + 1)


def _timeout(s: _Timeout, children: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Timeout(name=s.name or "Timeout", child=children[0], duration=s.seconds)


def _until_goal(s: _UntilGoal, children: list[Behaviour]) -> Behaviour:
    return behaviours.UntilGoal(name=s.name or "UntilGoal", child=children[0], rounds=s.rounds)


def _inverter(s: _Decorator, children: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Inverter(name=s.name or "Inverter", child=children[0])


def _leaf(cls: type[Behaviour], default: str) -> Callable[[_Leaf, list[Behaviour]], Behaviour]:
    return lambda s, _: cls(name=s.name or default)


_NODES: dict[str, tuple[type, Callable[[Any, list[Behaviour]], Behaviour]]] = {
    "sequence": (_Composite, _sequence), "selector": (_Composite, _selector), "parallel": (_Parallel, _parallel),
    "retry": (_Retry, _retry), "timeout": (_Timeout, _timeout), "inverter": (_Decorator, _inverter),
    "until_goal": (_UntilGoal, _until_goal),
    "observe": (_Leaf, _leaf(behaviours.Observe, "Observe")), "plan": (_Leaf, _leaf(behaviours.Plan, "Plan")),
    "execute": (_Leaf, _leaf(behaviours.Execute, "Execute"))}
"""Node type → (its settings, its factory taking the settings and the built children)."""
_NAMED = ("attempts", "seconds", "rounds")
"""Settings that may name a number of the task file."""


class _Builder:
    """Builds the nodes of one tree file, collecting every problem on the way."""

    def __init__(self, path: Path, config: TaskConfig) -> None:
        self.path, self.config = path, config
        self.problems: list[str] = []

    def node(self, spec: object, where: str) -> Behaviour | None:
        """The node ``spec`` at path ``where`` (``root``, ``root.sequence.children[1]``); None on problems."""
        if not isinstance(spec, dict) or len(spec) != 1:
            self.problems.append(f"node {where}: expected a mapping with exactly one key, the node type "
                                 f"(one of {', '.join(_NODES)}), found {_describe(spec)}")
            return None
        (type_, settings), = spec.items()
        if type_ not in _NODES:
            close = difflib.get_close_matches(str(type_), _NODES, n=1)
            hint = f"did you mean {close[0]}?" if close else f"known: {', '.join(sorted(_NODES))}"
            self.problems.append(f"node {where}: unknown node type {type_!r} ({hint})")
            return None
        where = f"{where}.{type_}"
        cls, factory = _NODES[type_]
        values = self.settings(settings)
        try:
            parsed: Any = parse(cls, values, str(self.path), where)
        except ConfigError as error:
            self.problems += error.problems
            parsed = None
        children = self.children(settings, where) if isinstance(settings, dict) else []
        built = [child for child in children if child is not None]
        if parsed is None or len(built) < len(children):
            return None
        return factory(parsed, built)

    def settings(self, settings: object) -> object:
        """``settings`` with named task-file numbers in place of their names, and the child
        nodes as placeholders (they are checked on their own, with their own paths)."""
        if not isinstance(settings, dict):
            return settings
        values = dict(settings)
        for key in _NAMED:
            if isinstance(values.get(key), str):
                values[key] = self.named(values[key])
        if isinstance(values.get("children"), list):
            values["children"] = [0] * len(values["children"])
        if "child" in values:
            values["child"] = 0
        return values

    def named(self, name: str) -> object:
        """The number the task file gives ``name`` (``max_replans``); ``name`` itself when none."""
        value = getattr(self.config, name, None) if not name.startswith("_") else None
        return value if isinstance(value, (int, float)) and not isinstance(value, bool) else name

    def children(self, settings: dict[Any, Any], where: str) -> list[Behaviour | None]:
        if isinstance(settings.get("children"), list):
            return [self.node(c, f"{where}.children[{i}]") for i, c in enumerate(settings["children"])]
        if "child" in settings:
            return [self.node(settings["child"], f"{where}.child")]
        return []


def _describe(spec: object) -> str:
    if isinstance(spec, dict):
        return f"a mapping with {len(spec)} keys ({', '.join(map(str, spec))})" if spec else "an empty mapping"
    text = repr(spec)
    return f"{kind(spec)} ({text if len(text) <= 60 else text[:57] + '...'})"


def build_tree(config: TaskConfig) -> py_trees.trees.BehaviourTree:
    """The tree the task file names (default ``trees/assembly.yaml``); ``ConfigError`` on a bad file.

    Only ``config.tree``, and the task-file numbers a tree names (``max_replans``), are used.
    """
    path = Path(config.tree)
    builder = _Builder(path, config)
    root = builder.node(read_yaml(path), "root")
    if builder.problems or root is None:
        raise ConfigError(str(path), builder.problems)
    return py_trees.trees.BehaviourTree(root)
