"""Fault injection: after a skill succeeds, maybe make it a failure (seeded).

Probabilities are per skill name; a name also covers the skills it prefixes with
an underscore (``assemble`` covers ``assemble_f_square``, ``assemble_f_cap``, ...).
What a fault does to the world is the task domain's (``Episode.inject_fault``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from joinery.domains.api import Episode
from joinery.skills.api import SkillCall


def covers(fault: str, skill: str) -> bool:
    """Whether a fault named ``fault`` applies to actions of ``skill``."""
    return skill == fault or skill.startswith(fault + "_")


def unknown_faults(faults: Iterable[str], skills: Iterable[str]) -> list[str]:
    """The fault names that cover none of ``skills``."""
    skills = tuple(skills)
    return [f for f in faults if not any(covers(f, s) for s in skills)]


@dataclass
class FaultInjector:
    """Per-skill fault probabilities; ``rng`` is the run's seeded generator."""

    probabilities: Mapping[str, float]
    rng: np.random.Generator

    def _chance(self, skill: str) -> bool:
        key = skill if skill in self.probabilities else next(
            (f for f in sorted(self.probabilities) if covers(f, skill)), None)
        p = self.probabilities.get(key, 0.0) if key is not None else 0.0
        return p > 0 and float(self.rng.random()) < p

    def after(self, call: SkillCall, episode: Episode) -> str | None:
        """Maybe perturb the episode's world after ``call`` succeeded; return what was done."""
        if not self._chance(call.name):
            return None
        return episode.inject_fault(call, self.rng)
