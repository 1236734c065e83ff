"""What a skill is: the code that executes one kind of fine action, tick by tick.

A skill's ``run`` is a generator: it yields after every control period (the
executive advances the simulation and ticks the tree in between, so nothing
blocks) and finally returns a ``SkillOutcome``. Raising fails the action; the
executive replans, it does not crash.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from joinery.errors import SkillError


@dataclass(frozen=True)
class SkillCall:
    """The fine action to execute: its name (the skill's) and arguments."""

    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"

    def unpack(self, *names: str) -> tuple[str, ...]:
        """The arguments, checked against the expected ``names`` (a call of another arity raises ``SkillError``)."""
        if len(self.args) != len(names):
            raise SkillError(f"{self}: expected arguments ({', '.join(names)}), got {len(self.args)}")
        return self.args


@dataclass(frozen=True)
class SkillOutcome:
    """How an action ended: ``success`` as the skill judged it, and why."""

    success: bool
    message: str = ""
    data: dict[str, Any] = field(default_factory=dict)


SkillRun = Generator[None, None, SkillOutcome]


@runtime_checkable
class Skill(Protocol):
    """Executes fine actions named ``name`` in a world given by the context.

    A skill may also have ``domains``, a tuple of the task domains it serves (the
    context it runs with is theirs); without it, it serves every domain.
    """

    @property
    def name(self) -> str:
        """The fine action it executes (read-only: a frozen dataclass's field will do)."""
        ...

    def run(self, context: Any, call: SkillCall) -> SkillRun:
        """Yield once per control period; return the outcome."""
        ...


class Stepped(Protocol):
    """A world a skill can be driven in: it steps one control period at a time."""

    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        ...

    def step(self) -> None:
        """Advance one control period."""


def drive(skill: Skill, context: Any, call: SkillCall, world: Stepped, max_time: float) -> SkillOutcome:
    """Run a skill to its end outside the executive (tests, scripts), stepping ``world`` after
    every yield; a skill still running after ``max_time`` simulated seconds is closed and fails."""
    limit = world.time + max_time
    run = skill.run(context, call)
    try:
        while True:
            next(run)
            world.step()
            if world.time > limit:
                run.close()
                return SkillOutcome(False, f"{call} still running after {max_time:.1f} s of simulated time")
    except StopIteration as stop:
        return stop.value
