"""The defaults of a ``Domain``: its task-file keys are the fields of one settings dataclass.

A domain subclasses ``DomainBase`` with ``section`` (a frozen dataclass of its keys as a task
file writes them, read by ``joinery.settings.parse``: types, defaults and every problem named by
key) and writes ``settings`` (the section as the task runs it) and ``load``; ``problems`` adds
what the types cannot say (a block on a spot that does not exist).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, Generic, TypeVar

from joinery.errors import ConfigError
from joinery.settings import parse, written_keys
from joinery.skills.sim.settings import SimSettings

from .api import Task, TaskSettings

S = TypeVar("S")


class DomainBase(ABC, Generic[S]):
    """A task family whose keys are ``section``'s fields (``domains.api.Domain``)."""

    name: ClassVar[str]
    section: ClassVar[type]
    """The dataclass of the domain's keys as written."""
    tree: Path | None = None
    simulation: SimSettings = SimSettings()

    @property
    def keys(self) -> tuple[str, ...]:
        return written_keys(self.section)

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> TaskSettings:
        written: S = parse(self.section, dict(section), source)
        found = self.problems(written, base)
        if found:
            raise ConfigError(source, found)
        return self.settings(written, base, source)

    def problems(self, written: S, base: Path) -> list[str]:
        """What is wrong with a section beyond its types (nothing by default)."""
        return []

    @abstractmethod
    def settings(self, written: S, base: Path, source: str) -> TaskSettings:
        """The section as the task runs it (paths resolved from ``base``; ``ConfigError`` for late problems)."""

    @abstractmethod
    def load(self, settings: TaskSettings) -> Task: ...
