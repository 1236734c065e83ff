"""Behaviour trees from YAML descriptions (trees/*.yaml), built by factory functions.

A node is a one-key mapping ``{type: {settings}}`` (empty settings may be left out:
``plan:``). Composites: ``sequence`` and ``selector`` (``name``, ``memory``: a
boolean, default true; ``children``: a non-empty list of nodes), ``parallel``
(``name``, ``policy``: success_on_all | success_on_one, ``children``). Decorators:
``retry`` (``name``, ``attempts``: an integer >= 0, failures retried; ``child``),
``timeout`` (``name``, ``seconds`` > 0; ``child``), ``inverter`` (``name``,
``child``). Behaviours: ``observe``, ``plan``, ``execute`` (``name``). ``attempts``
and ``seconds`` may name a number of the task file (``attempts: max_replans``).

The task's domain may add node types of its own (``Domain.nodes``, see
``domains.nodes``; Tool Tidy's ``until_goal``); one named like a core type is refused
with a ``DomainError`` naming the domain's plugin.

A tree file is checked as strictly as a task file: every problem of every node (an
unknown key, a wrong type, a node that is no one-key mapping) is reported at once in
one ``ConfigError`` that names the file and the node's path, e.g.
``root.retry.child.sequence.children[1]``.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import py_trees
from annotated_types import Ge, Gt

from joinery.domains.nodes import Behaviour, Nodes, NodeType, TreeNodes
from joinery.domains.registry import DomainRegistry
from joinery.errors import ConfigError, DomainError
from joinery.settings import kind, parse, read_yaml

from . import behaviours

if TYPE_CHECKING:
    from .config import TaskConfig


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


def _inverter(s: _Decorator, children: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Inverter(name=s.name or "Inverter", child=children[0])


def _leaf(cls: type[Behaviour], default: str) -> NodeType:
    return NodeType(_Leaf, lambda s, _: cls(name=s.name or default))


CORE: Mapping[str, NodeType] = {
    "sequence": NodeType(_Composite, _sequence), "selector": NodeType(_Composite, _selector),
    "parallel": NodeType(_Parallel, _parallel), "retry": NodeType(_Retry, _retry, named=("attempts",)),
    "timeout": NodeType(_Timeout, _timeout, named=("seconds",)), "inverter": NodeType(_Decorator, _inverter),
    "observe": _leaf(behaviours.Observe, "Observe"), "plan": _leaf(behaviours.Plan, "Plan"),
    "execute": _leaf(behaviours.Execute, "Execute")}
"""The core's node types; a task's domain may add its own (``node_types``)."""


def node_types(domains: DomainRegistry, domain: str) -> dict[str, NodeType]:
    """The node types the trees of ``domain``'s tasks may use: the core's, then the domain's own.

    ``DomainError`` naming the domain's plugin for a node type named like a core one, or one
    that is no ``NodeType``.
    """
    definition = domains.get(domain)
    own: Mapping[str, object] = definition.nodes if isinstance(definition, TreeNodes) else {}
    problems = [f"{name!r} is a core node type" for name in own if name in CORE]
    problems += [f"{name!r} is no NodeType (found {kind(t)})" for name, t in own.items() if not isinstance(t, NodeType)]
    if problems:
        raise DomainError(f"{domains.origin(domain)}: its tree node types are refused: {'; '.join(problems)} "
                          "(a domain adds node types, it never replaces the core's)")
    return {**CORE, **{name: t for name, t in own.items() if isinstance(t, NodeType)}}


class _Builder:
    """Builds the nodes of one tree file, collecting every problem on the way."""

    def __init__(self, path: Path, config: TaskConfig, types: Mapping[str, NodeType]) -> None:
        self.path, self.config, self.types = path, config, types
        self.problems: list[str] = []

    def node(self, spec: object, where: str) -> Behaviour | None:
        """The node ``spec`` at path ``where`` (``root``, ``root.sequence.children[1]``); None on problems."""
        if not isinstance(spec, dict) or len(spec) != 1:
            self.problems.append(f"node {where}: expected a mapping with exactly one key, the node type "
                                 f"(one of {', '.join(self.types)}), found {_describe(spec)}")
            return None
        (type_, settings), = spec.items()
        if type_ not in self.types:
            close = difflib.get_close_matches(str(type_), self.types, n=1)
            hint = f"did you mean {close[0]}?" if close else f"known: {', '.join(sorted(self.types))}"
            self.problems.append(f"node {where}: unknown node type {type_!r} ({hint})")
            return None
        where = f"{where}.{type_}"
        node_type = self.types[type_]
        values = self.settings(settings, node_type.named)
        try:
            parsed: Any = parse(node_type.settings, values, str(self.path), where)
        except ConfigError as error:
            self.problems += error.problems
            parsed = None
        children = self.children(settings, where) if isinstance(settings, dict) else []
        built = [child for child in children if child is not None]
        if parsed is None or len(built) < len(children):
            return None
        return node_type.build(parsed, built)

    def settings(self, settings: object, named: tuple[str, ...]) -> object:
        """``settings`` with the task-file numbers its ``named`` keys name in place of the names,
        and the child nodes as placeholders (they are checked on their own, with their own paths)."""
        if not isinstance(settings, dict):
            return settings
        values = dict(settings)
        for key in named:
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


def build_tree(config: TaskConfig, domains: DomainRegistry | None = None) -> py_trees.trees.BehaviourTree:
    """The tree the task file names (default ``trees/assembly.yaml``); ``ConfigError`` on a bad file.

    Only ``config.tree``, ``config.domain`` (whose node types join the core's, see ``node_types``;
    the domain is looked up in ``domains``, the installed ones by default) and the task-file
    numbers a tree names (``max_replans``) are used.
    """
    types = node_types(domains if domains is not None else DomainRegistry.discover(), config.domain)
    path = Path(config.tree)
    builder = _Builder(path, config, types)
    root = builder.node(read_yaml(path), "root")
    if builder.problems or root is None:
        raise ConfigError(str(path), builder.problems)
    return py_trees.trees.BehaviourTree(root)
