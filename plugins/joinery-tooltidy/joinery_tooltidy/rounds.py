"""The tree node ``until_goal`` of Tool Tidy's tree: plan again with what has been observed.

``until_goal`` (``name``, ``rounds``: an integer >= 1, may name a number of the task file;
``child``) is the domain's node type (``TidyDomain.nodes``); ``UntilGoal`` is its behaviour.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any

import py_trees
from annotated_types import Ge
from py_trees.common import Status

from joinery.domains.nodes import Behaviour, NodeType

if TYPE_CHECKING:
    from joinery.executive.runtime import Runtime


class UntilGoal(py_trees.decorators.Decorator):
    """Runs its child again while the child succeeds but the task's goal is not reached.

    A domain that learns as it acts (Tool Tidy knows no tool before it has perceived the
    workbench) plans with what it knows; once that plan is carried out, the next round
    plans with what has been observed since. Such a round is no replan: it is recorded
    as a ``round`` event. After ``rounds`` rounds without reaching the goal the node
    fails (the run then stops, or an outer ``retry`` replans). A child's failure fails it.
    ``setup(runtime=...)`` receives the run's ``Runtime``.
    """

    def __init__(self, name: str, child: Behaviour, rounds: int):
        super().__init__(name=name, child=child)
        self.rounds, self.done = rounds, 0

    def setup(self, **kwargs: Any) -> None:
        self.runtime: Runtime = kwargs["runtime"]

    def initialise(self) -> None:
        self.done = 0

    def update(self) -> Status:
        status = self.decorated.status
        if status is not Status.SUCCESS:
            return status
        rt = self.runtime
        if rt.episode.progress(rt.episode.observe().fine).complete:
            return Status.SUCCESS
        self.done += 1
        if self.done >= self.rounds:
            rt.failed(f"the goal is not reached after {self.rounds} rounds of planning with what was observed")
            return Status.FAILURE
        rt.event("round", number=self.done + 1, reason="the plan is carried out but the goal is not reached: "
                                                         "planning again with what has been observed")
        rt.progress(f"round {self.done + 1}: planning with what has been observed")
        return Status.RUNNING


@dataclass(frozen=True)
class _UntilGoal:
    child: object
    name: str | None = None
    rounds: Annotated[int, Ge(1)] = 3


def _until_goal(s: _UntilGoal, children: list[Behaviour]) -> Behaviour:
    return UntilGoal(name=s.name or "UntilGoal", child=children[0], rounds=s.rounds)


NODES = {"until_goal": NodeType(_UntilGoal, _until_goal, named=("rounds",))}
"""The node types Tool Tidy's tree files may use beside the core's."""
