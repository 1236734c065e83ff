"""An example third-party Joinery skill plugin: ``wait(N)`` idles for N control periods.

Registered through the entry point ``example = "joinery_example_skill"`` of the
``joinery.skills`` group; see the distribution's README.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from joinery.hookspecs import hookimpl
from joinery.skills.api import Skill, SkillCall, SkillOutcome, SkillRun

__all__ = ["WaitSkill", "joinery_register_skills"]


class WaitSkill:
    """``wait(N)``: yield for N control periods (default 1), then succeed; the world is not touched."""

    name = "wait"

    def run(self, context: Any, call: SkillCall) -> SkillRun:
        """Yield once per control period; a bad N fails the action before any period passes."""
        try:
            periods = int(call.args[0]) if call.args else 1
        except ValueError:
            return SkillOutcome(False, f"{call}: N must be a whole number of control periods")
        if periods < 0:
            return SkillOutcome(False, f"{call}: N must not be negative")
        for _ in range(periods):
            yield
        return SkillOutcome(True, f"waited {periods} control period(s)", {"periods": periods})


@hookimpl
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Register the ``wait`` skill."""
    register(WaitSkill())
