"""What a task must offer the planning pipeline (implemented by e.g. domains.beams.task)."""

from __future__ import annotations

import threading
from typing import Protocol

from .problem import Problem
from .result import Action, Fluent, State


class TransitionSystem(Protocol):
    """A Python model of a layer's dynamics, used for independent replay."""

    def check(self, state: State, action: Action) -> str | None:
        """Why ``action`` cannot be executed in ``state``; None when it can."""

    def apply(self, state: State, action: Action) -> State:
        """The successor state."""


class FineTransitionSystem(TransitionSystem, Protocol):
    def project(self, state: State) -> State:
        """The coarse state a fine state refines (bridge axioms)."""


class TaskDomain(Protocol):
    """A task with abstract, coarse and fine layers, and the transition systems that replay them."""

    @property
    def name(self) -> str: ...
    @property
    def abstract_system(self) -> TransitionSystem: ...
    @property
    def coarse_system(self) -> TransitionSystem: ...
    @property
    def fine_system(self) -> FineTransitionSystem: ...

    def abstract_problem(self, state: State) -> Problem:
        """The abstract layer's problem from a coarse state (its ``initial`` is the abstract state)."""
        ...
    def abstract_goal(self) -> tuple[Fluent, ...]:
        """What the abstract sequence must reach (checked by replay)."""
        ...
    def unsolvable_reason(self, state: State, deadline: float | None,
                          cancel: threading.Event | None = None) -> str:
        """Why no abstract sequence exists from ``state`` (a diagnosis, within the deadline)."""
        ...
    def subgoals(self, abstract: tuple[Action, ...], state: State) -> list[tuple[Fluent, ...]]: ...
    def full_goal(self) -> tuple[Fluent, ...]: ...
    def coarse_initial(self) -> State: ...
    def coarse_problem(self, state: State, goal: tuple[Fluent, ...], label: str) -> Problem: ...
    def fine_initial(self) -> State: ...
    def fine_problem(self, state: State, before: State, action: Action, after: State, prune: bool) -> Problem: ...
