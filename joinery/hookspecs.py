"""The markers of Joinery's plugin hooks; each hook is specified beside its registry.

A plugin is a module (or object) implementing one or both hooks, exposed through an
entry point of its group (the hooks: ``skills.registry.SkillHooks``,
``domains.registry.DomainHooks``)::

    [project.entry-points."joinery.skills"]
    my_skills = "my_package.skills"          # implements joinery_register_skills

    [project.entry-points."joinery.domains"]
    my_domain = "my_package.domain"          # implements joinery_register_domains

Hooks are called with keyword arguments only; specs only ever gain arguments.
"""

from __future__ import annotations

import pluggy

PROJECT = "joinery"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)
