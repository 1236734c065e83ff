"""A planning problem handed to the solver: programs, facts, initial state and bounds."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .result import Fluent, State, Term


@dataclass(frozen=True)
class Problem:
    """One horizon search: the plan length lies in ``lower..upper`` (both admissible).

    ``facts`` are static atoms (terms, possibly nested: ``("start", ("loc", "a", "left"))``);
    ``initial`` the inertial fluents at step 0 (given to the programs as ``init/1``); ``goal``
    the fluents required at the horizon.
    """

    label: str
    programs: tuple[Path, ...]
    facts: tuple[Term, ...]
    initial: State
    goal: tuple[Fluent, ...]
    lower: int
    upper: int
