"""The built-in skills, registered through the same entry point as any plugin.

``joinery.skills`` entry point ``builtin = "joinery.skills.builtin"``: ``move_f``,
``move_local``, ``pick_up_f``, ``putdown_f``, ``assemble_f_square``,
``assemble_f_cap``, ``assemble_f_through``, ``assemble_f_rotate``, ``fasten`` and
``push``, all executing in a ``skills.context.SkillContext`` and serving the beam
domain only (``domains = ("beams",)``).
"""

from __future__ import annotations

from collections.abc import Callable

from joinery.hookspecs import hookimpl

from ..api import Skill
from .assemble import Assemble, assemble_skills
from .fasten import Fasten
from .grasp import PickUpF, PutdownF
from .motion import MoveF, MoveLocal
from .push import Push

__all__ = ["Assemble", "Fasten", "MoveF", "MoveLocal", "PickUpF", "Push", "PutdownF", "builtin_skills",
           "joinery_register_skills"]


def builtin_skills() -> list[Skill]:
    """One instance of every built-in skill."""
    return [MoveF(), MoveLocal(), PickUpF(), PutdownF(), *assemble_skills(), Fasten(), Push()]


@hookimpl
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Register every built-in skill."""
    for skill in builtin_skills():
        register(skill)
