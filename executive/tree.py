"""Behaviour trees from YAML descriptions (trees/*.yaml), built by factory functions.

A node is a one-key mapping ``{type: {settings}}``. Composites: ``sequence`` and
``selector`` (``name``, ``memory``, ``children``), ``parallel`` (``name``, ``policy``:
success_on_all | success_on_one, ``children``). Decorators: ``retry`` (``name``,
``attempts``, ``child``), ``timeout`` (``name``, ``seconds``, ``child``), ``inverter``.
Behaviours: ``observe``, ``plan``, ``execute``. A setting may name a task-file value
(``max_replans``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import py_trees
import yaml

from joinery.errors import ConfigError

from . import behaviours
from .config import TaskConfig

_BEHAVIOURS: dict[str, type[py_trees.behaviour.Behaviour]] = {
    "observe": behaviours.Observe, "plan": behaviours.Plan, "execute": behaviours.Execute}


class _Builder:
    def __init__(self, path: Path, config: TaskConfig):
        self.path, self.config = path, config
        self.factories: dict[str, Callable[[str, dict[str, Any]], py_trees.behaviour.Behaviour]] = {
            "sequence": self._sequence, "selector": self._selector, "parallel": self._parallel,
            "retry": self._retry, "timeout": self._timeout, "inverter": self._inverter}

    def fail(self, where: str, message: str) -> ConfigError:
        return ConfigError(str(self.path), [f"{where}: {message}"])

    def value(self, where: str, settings: dict[str, Any], key: str, kind: type, default: Any = None) -> Any:
        raw = settings.get(key, default)
        if isinstance(raw, str) and kind is not str:
            raw = getattr(self.config, raw, raw)
        if raw is None or not isinstance(raw, kind):
            raise self.fail(where, f"{key} must be a {getattr(kind, '__name__', 'number')}, found {raw!r}")
        return raw

    def node(self, spec: Any, where: str) -> py_trees.behaviour.Behaviour:
        if not isinstance(spec, dict) or len(spec) != 1:
            raise self.fail(where, "a node is a mapping with exactly one key, its type")
        (kind, settings), = spec.items()
        settings = settings or {}
        where = f"{where}.{kind}"
        if kind in _BEHAVIOURS:
            return _BEHAVIOURS[kind](name=settings.get("name", kind.capitalize()))
        if kind not in self.factories:
            known = ", ".join(sorted([*self.factories, *_BEHAVIOURS]))
            raise self.fail(where, f"unknown node type {kind!r} (known: {known})")
        return self.factories[kind](where, settings)

    def children(self, where: str, settings: dict[str, Any]) -> list[py_trees.behaviour.Behaviour]:
        specs = settings.get("children")
        if not isinstance(specs, list) or not specs:
            raise self.fail(where, "children must be a non-empty list")
        return [self.node(c, f"{where}[{i}]") for i, c in enumerate(specs)]

    def _sequence(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        return py_trees.composites.Sequence(name=s.get("name", "Sequence"), memory=bool(s.get("memory", True)),
                                            children=self.children(where, s))

    def _selector(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        return py_trees.composites.Selector(name=s.get("name", "Selector"), memory=bool(s.get("memory", True)),
                                            children=self.children(where, s))

    def _parallel(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        policies = {"success_on_all": py_trees.common.ParallelPolicy.SuccessOnAll(),
                    "success_on_one": py_trees.common.ParallelPolicy.SuccessOnOne()}
        policy = s.get("policy", "success_on_all")
        if policy not in policies:
            raise self.fail(where, f"policy must be one of {', '.join(policies)}")
        return py_trees.composites.Parallel(name=s.get("name", "Parallel"), policy=policies[policy],
                                            children=self.children(where, s))

    def _child(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        if "child" not in s:
            raise self.fail(where, "a decorator needs a child")
        return self.node(s["child"], where)

    def _retry(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        attempts = self.value(where, s, "attempts", int, 1)
        return py_trees.decorators.Retry(name=s.get("name", "Retry"), child=self._child(where, s),
                                         num_failures=attempts + 1)

    def _timeout(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        seconds = float(self.value(where, s, "seconds", (int, float)))  # type: ignore[arg-type]
        return py_trees.decorators.Timeout(name=s.get("name", "Timeout"), child=self._child(where, s), duration=seconds)

    def _inverter(self, where: str, s: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        return py_trees.decorators.Inverter(name=s.get("name", "Inverter"), child=self._child(where, s))


def build_tree(config: TaskConfig) -> py_trees.trees.BehaviourTree:
    """The tree the task file names (default ``trees/assembly.yaml``)."""
    path = Path(config.tree)
    try:
        spec = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(str(config.path), [f"tree: cannot read {path}: {exc.strerror}"]) from exc
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), [f"YAML syntax: {exc}"]) from exc
    return py_trees.trees.BehaviourTree(_Builder(path, config).node(spec, "root"))
