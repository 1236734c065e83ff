"""The beam cell's skills, registered through the same entry point as any plugin.

``joinery.skills`` entry point ``beams = "joinery.domains.beams.skills"``: ``move_f``,
``move_local``, ``pick_up_f``, ``putdown_f``, ``assemble_f_square``,
``assemble_f_cap``, ``assemble_f_through``, ``assemble_f_rotate``, ``fasten`` and
``push``, all executing in a ``context.SkillContext`` and serving the beam domain
only (``domains = ("beams",)``).
"""

from __future__ import annotations

from collections.abc import Callable

from joinery.hookspecs import hookimpl
from joinery.skills.api import Skill

from .assemble import Assemble, assemble_skills
from .fasten import Fasten
from .grasp import PickUpF, PutdownF
from .motion import MoveF, MoveLocal
from .push import Push

__all__ = ["Assemble", "Fasten", "MoveF", "MoveLocal", "PickUpF", "Push", "PutdownF", "beam_skills",
           "joinery_register_skills"]


def beam_skills() -> list[Skill]:
    """One instance of every beam skill."""
    return [MoveF(), MoveLocal(), PickUpF(), PutdownF(), *assemble_skills(), Fasten(), Push()]


@hookimpl
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Register every beam skill."""
    for skill in beam_skills():
        register(skill)
