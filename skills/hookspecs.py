"""The one hook specification of Joinery's skill plugins.

A plugin is a module (or object) with a ``joinery_register_skills`` implementation,
exposed through the entry-point group ``joinery.skills``::

    [project.entry-points."joinery.skills"]
    my_skills = "my_package.skills"
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from .api import Skill

PROJECT = "joinery"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Fires once while the skill registry loads plugins.

    Call ``register(skill)`` for every skill the plugin provides; the registry
    rejects a second skill for the same action name, naming both plugins. The
    return value is ignored.
    """
