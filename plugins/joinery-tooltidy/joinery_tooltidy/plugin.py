"""The ``tooltidy`` task domain, registered through the ``joinery.domains`` entry point.

This slice reads and checks task files (``settings``) and holds the planning model
(``planning.TidyPlanning`` for a workbench as observed); ``load`` refuses with a
``DomainError`` because the simulated cell, the skills and the observer do not exist yet.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NoReturn

from joinery.domains.api import Domain, TaskSettings
from joinery.errors import ConfigError, DomainError, GeometryError
from joinery.hookspecs import hookimpl
from joinery.settings import parse

from .scene import board, tools
from .settings import TidySettings, _Section, problems, resolved


class TidyDomain:
    """Tools on a workbench put back on a shadow board or handed to a person."""

    name = "tooltidy"
    keys: tuple[str, ...] = ("tools", "stow", "handover", "workbench", "board", "handover_zone", "clearance",
                             "instance_set")

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> TidySettings:
        """Check the domain's keys; every problem, each naming its key, in one ``ConfigError``.

        Besides the types: classes, counts, reach of the areas, and whether the board
        holds a pocket for every tool (the instances' outlines: milliseconds of work).
        """
        written = parse(_Section, dict(section), source)
        found = problems(written)
        label = Path(source).stem if source.endswith((".yaml", ".yml")) else "tooltidy"
        settings = resolved(written, label)
        if not found:
            try:
                board(settings, tools(settings), source)
            except GeometryError as exc:
                found += exc.problems
        if found:
            raise ConfigError(source, found)
        return settings

    def load(self, settings: TaskSettings) -> NoReturn:
        raise DomainError("tooltidy: only the task files and the planning model exist so far; the simulated cell, "
                          "the skills and the observer (perception in the loop) are not built yet")


@hookimpl
def joinery_register_domains(register: Callable[[Domain], None]) -> None:
    """Register the Tool Tidy domain."""
    register(TidyDomain())
