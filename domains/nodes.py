"""Behaviour-tree node types a domain adds to its tree files (``Domain.nodes``, see ``TreeNodes``).

The executive's tree builder (``executive.tree``) reads a node ``{type: {settings}}`` by its
``NodeType``: the settings are checked as strictly as a task file's, the child nodes are
built first, then ``build`` makes the behaviour. A domain's node types join the core's
(``sequence``, ``retry``, ``plan``, ...) for the trees of its tasks; one named like a core
type is refused, naming the domain's plugin.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Annotated, Any, Protocol, runtime_checkable

import py_trees
from annotated_types import MinLen

Behaviour = py_trees.behaviour.Behaviour
Nodes = Annotated[tuple[object, ...], MinLen(1)]
"""The type of a ``children`` setting: a non-empty list of nodes."""


@dataclass(frozen=True)
class NodeType:
    """How one node type of tree files is read and built.

    ``settings`` is a frozen dataclass of the node's keys (read by ``joinery.settings.parse``);
    a field ``child: object`` takes one child node, ``children: Nodes`` a non-empty list.
    ``build(settings, children)`` makes the behaviour from the parsed settings and the built
    children (none for a leaf); its ``__init__`` must be cheap (a tree renders without a world).
    ``named`` are the settings that may name a number of the task file (``attempts: max_replans``).
    """

    settings: type
    build: Callable[[Any, list[Behaviour]], Behaviour]
    named: tuple[str, ...] = ()


@runtime_checkable
class TreeNodes(Protocol):
    """A domain whose tree files use node types of its own (an optional member of ``Domain``)."""

    @property
    def nodes(self) -> Mapping[str, NodeType]:
        """Node type name → its ``NodeType``; no name of a core node type."""
        ...
