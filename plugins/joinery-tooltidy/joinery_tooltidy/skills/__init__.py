"""Tool Tidy's skills, registered through the ``joinery.skills`` entry point ``tooltidy``.

Each serves the ``tooltidy`` domain only and runs in a ``context.TidyContext``: ``move_f``
(``moving``), ``look_f`` and ``identify_f`` (``looking``), ``pick_up_for_f`` (``picking``),
``stow_f`` and ``hand_over_f`` (``placing``). Beside them: ``context`` (``TidyContext``,
``TidySkillSettings``), ``grasps`` (the Panda's task-oriented grasps), ``handling`` (one
grasp's motions) and ``turning`` (a tool on its side turned over before a stow).
"""

from __future__ import annotations

from collections.abc import Callable

from joinery.hookspecs import hookimpl
from joinery.skills.api import Skill

from .looking import IdentifyF, LookF
from .moving import MoveF
from .picking import PickUpForF
from .placing import HandOverF, StowF


@hookimpl
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Register the Tool Tidy skills."""
    for skill in (MoveF(), LookF(), IdentifyF(), PickUpForF(), StowF(), HandOverF()):
        register(skill)
