"""The defaults of an ``Episode``: a domain's episode subclasses ``EpisodeBase`` and writes only
what is its own (its skill context, its observation and its measure of progress)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, Generic, TypeVar

import numpy as np

from .api import Progress, World

if TYPE_CHECKING:
    from joinery.planners.domain import TaskDomain
    from joinery.planners.pipeline import Start
    from joinery.planners.result import Action, State
    from joinery.skills.api import SkillCall

W = TypeVar("W", bound=World)


class EpisodeBase(ABC, Generic[W]):
    """One run of seed ``seed`` in ``world``, planned with ``planning`` (``domains.api.Episode``)."""

    def __init__(self, world: W, planning: TaskDomain, seed: int):
        self._world = world
        self._planning = planning
        self.rng = np.random.default_rng(seed + 1)
        """What the run's skills draw from (seeded apart from the executive's faults, which use ``seed``)."""

    @property
    def world(self) -> W:
        return self._world

    @property
    def planning(self) -> TaskDomain:
        """The task's problems (an episode whose belief grows gives the problems as now known)."""
        return self._planning

    @property
    @abstractmethod
    def skill_context(self) -> object: ...

    @abstractmethod
    def observe(self) -> Start: ...

    @abstractmethod
    def progress(self, state: State) -> Progress: ...

    def mismatches(self, expected: State, observed: State) -> list[str]:
        """Every fluent the plan expects that is not observed, and every one observed that it does not expect."""
        return ([f"expected {f}, not observed" for f in sorted(expected - observed, key=str)]
                + [f"observed {f}, not expected" for f in sorted(observed - expected, key=str)])

    def needless(self, action: Action) -> str | None:
        """No action is ever skipped."""
        return None

    def describe(self, state: State) -> dict[str, Any]:
        """Nothing beyond the counts of ``progress``."""
        return {}

    def inject_fault(self, call: SkillCall, rng: np.random.Generator) -> str | None:
        """No faults."""
        return None

    def audit(self) -> dict[str, Any]:
        """No truth beyond the observer (it reads the truth)."""
        return {}

    def close(self) -> None:
        self._world.close()
