"""Finding skills: one pluggy manager over the ``joinery.skills`` entry points.

The built-in skills come through the same entry point as any third-party plugin.
Unknown actions, two skills for one action and plugins that fail to import are
reported by name.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterable
from dataclasses import dataclass
from importlib.metadata import entry_points

import pluggy

from joinery.errors import SkillError

from . import hookspecs
from .api import Skill

log = logging.getLogger(__name__)

GROUP = "joinery.skills"


@dataclass(frozen=True)
class SkillEntry:
    """A registered skill and where it comes from."""

    skill: Skill
    plugin: str
    distribution: str


class SkillRegistry:
    """Skills by action name."""

    def __init__(self) -> None:
        self.manager = pluggy.PluginManager(hookspecs.PROJECT)
        self.manager.add_hookspecs(hookspecs)
        self.entries: dict[str, SkillEntry] = {}
        self.load_errors: list[str] = []

    @classmethod
    def discover(cls, blocked: Iterable[str] = ()) -> SkillRegistry:
        """Load every installed plugin of the entry-point group (except ``blocked``)."""
        registry = cls()
        blocked = set(blocked)
        for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
            if ep.name in blocked:
                continue
            distribution = ep.dist.name if ep.dist else "?"
            try:
                plugin = ep.load()
            except Exception as exc:  # a broken plugin is reported, the rest still load
                message = f"skill plugin {ep.name} ({ep.value}, distribution {distribution}) failed to import: {exc}"
                log.error("%s", message)
                registry.load_errors.append(message)
                continue
            registry.add(plugin, ep.name, distribution)
        return registry

    def add(self, plugin: object, name: str, distribution: str = "local") -> None:
        """Register a plugin object or module and collect its skills."""
        if isinstance(plugin, str):
            try:
                plugin = importlib.import_module(plugin)
            except Exception as exc:
                raise SkillError(f"skill plugin {name} ({plugin}, distribution {distribution}) failed to import: {exc}") from exc
        self.manager.register(plugin, name=name)
        self.manager.check_pending()

        def register(skill: Skill) -> None:
            if not isinstance(skill, Skill):
                raise SkillError(f"plugin {name} registered {skill!r}, which is not a skill (needs name and run)")
            if skill.name in self.entries:
                other = self.entries[skill.name]
                raise SkillError(f"two skills for action {skill.name}: plugin {other.plugin} "
                                 f"({other.distribution}) and plugin {name} ({distribution})")
            self.entries[skill.name] = SkillEntry(skill, name, distribution)

        for impl in self.manager.hook.joinery_register_skills.get_hookimpls():
            if impl.plugin_name == name:
                impl.function(register=register)

    def get(self, action: str) -> Skill:
        try:
            return self.entries[action].skill
        except KeyError:
            known = ", ".join(sorted(self.entries)) or "none"
            raise SkillError(f"no skill for action {action} (registered: {known})") from None

    def listing(self) -> list[dict[str, str]]:
        return [{"skill": n, "plugin": e.plugin, "distribution": e.distribution}
                for n, e in sorted(self.entries.items())]
