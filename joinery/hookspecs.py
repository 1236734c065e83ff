"""The hook specifications of Joinery's plugins, and the markers plugins use.

A plugin is a module (or object) implementing one or both hooks, exposed through an
entry point of its group::

    [project.entry-points."joinery.skills"]
    my_skills = "my_package.skills"          # implements joinery_register_skills

    [project.entry-points."joinery.domains"]
    my_domain = "my_package.domain"          # implements joinery_register_domains

Hooks are called with keyword arguments only; specs only ever gain arguments.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import pluggy

if TYPE_CHECKING:
    from joinery.domains.api import Domain
    from joinery.skills.api import Skill

PROJECT = "joinery"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def joinery_register_skills(register: Callable[[Skill], None]) -> None:
    """Fires once while the skill registry loads a plugin of ``joinery.skills``.

    Call ``register(skill)`` for every skill the plugin provides; the registry
    rejects a second skill for the same action name, naming both plugins. The
    return value is ignored.
    """


@hookspec
def joinery_register_domains(register: Callable[[Domain], None]) -> None:
    """Fires once while the domain registry loads a plugin of ``joinery.domains``.

    Call ``register(domain)`` for every task domain the plugin provides; the registry
    rejects a second domain with the same name, naming both plugins. The return value
    is ignored.
    """
