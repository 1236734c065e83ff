"""Plans and planning results as values (a failed plan is a status, not an error)."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import TypeAlias

Term: TypeAlias = "str | int | tuple[Term, ...]"
"""A Python ground term: a string or identifier, a number, or (function name, arguments...)."""
Fluent = tuple[str, ...]
"""A ground fluent: predicate name then constant arguments."""
State = frozenset[Fluent]


class PlanStatus(Enum):
    """Outcome of a planning call."""

    SOLVED = "solved"  #: every layer has a validated plan
    UNSATISFIABLE = "unsatisfiable"  #: no plan exists within the instance's bound
    TIMEOUT = "timeout"  #: the time limit was hit first
    CANCELLED = "cancelled"  #: planning was stopped from outside (the cancel event was set)


@dataclass(frozen=True)
class Action:
    """One planned action: 1-based ``step``, action ``name`` and its arguments."""

    step: int
    name: str
    args: tuple[str, ...]

    def as_dict(self) -> dict[str, object]:
        return {"step": self.step, "action": self.name, "args": list(self.args)}

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class Refinement:
    """The fine actions that implement one coarse action (indices into the plans)."""

    coarse_index: int
    fine_start: int
    fine_end: int


@dataclass(frozen=True)
class PlanResult:
    """Per-layer plans with timings; ``reason`` explains a failure."""

    status: PlanStatus
    reason: str | None = None
    abstract: tuple[Action, ...] = ()
    coarse: tuple[Action, ...] = ()
    fine: tuple[Action, ...] = ()
    refinements: tuple[Refinement, ...] = ()
    seconds: dict[str, float] = field(default_factory=dict)
    stats: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return {
            "status": self.status.value,
            "reason": self.reason,
            "abstract": [a.as_dict() for a in self.abstract],
            "coarse": [a.as_dict() for a in self.coarse],
            "fine": [a.as_dict() for a in self.fine],
            "seconds": {k: round(self.seconds.get(k, 0.0), 6) for k in ("abstract", "coarse", "fine", "total")},
        }
