"""Finding skills: the plugins of the ``joinery.skills`` entry points, by action name.

A skill serves every task domain, or only those it names in ``domains`` (the beam
cell's ``move_f`` and a block world's ``move_f`` can both be installed). Within a
domain, a skill for that domain is preferred to one for every domain. The built-in
skills come through the same entry point as any third-party plugin. Unknown actions,
two skills for one action and broken plugins are reported by name (see
``joinery.plugins``).
"""

from __future__ import annotations

from collections.abc import Callable

from joinery.errors import SkillError
from joinery.hookspecs import hookspec
from joinery.plugins import PluginHost

from .api import Skill

GROUP = "joinery.skills"


def skill_domains(skill: object) -> tuple[str, ...]:
    """The domains a skill serves (empty: every domain)."""
    return tuple(getattr(skill, "domains", ()))


def key(name: str, domain: str | None = None) -> str:
    """The registry key of skill ``name`` for ``domain`` (None: for every domain)."""
    return name if domain is None else f"{domain}/{name}"


class SkillHooks:
    """The hook of ``joinery.skills`` plugins."""

    @hookspec
    def joinery_register_skills(self, register: Callable[[Skill], None]) -> None:
        """Fires once while the skill registry loads a plugin of ``joinery.skills``.

        Call ``register(skill)`` for every skill the plugin provides; the registry
        rejects a second skill for the same action name, naming both plugins. The
        return value is ignored.
        """


class SkillRegistry(PluginHost[Skill]):
    """Skills by the name of the fine action they execute (and the domain they serve)."""

    group = GROUP
    kind = "skill"
    hook = "joinery_register_skills"
    specs = SkillHooks
    error = SkillError

    def invalid(self, item: object) -> str | None:
        if not isinstance(item, Skill):
            return "needs a name and a run method"
        if not isinstance(item.name, str) or not item.name or "/" in item.name:
            return "its name must be a non-empty string without '/'"
        domains = getattr(item, "domains", ())
        if not isinstance(domains, tuple) or not all(isinstance(d, str) and d for d in domains):
            return "its domains must be a tuple of domain names"
        return None

    def keys_of(self, item: Skill) -> tuple[str, ...]:
        return tuple(key(item.name, d) for d in skill_domains(item)) or (key(item.name),)

    def find(self, name: str, domain: str | None = None) -> str | None:
        """The registry key that serves action ``name`` in ``domain`` (None: no skill does)."""
        for candidate in ((key(name, domain),) if domain else ()) + (key(name),):
            if candidate in self.entries:
                return candidate
        return None

    def get(self, name: str, domain: str | None = None) -> Skill:
        """The skill executing action ``name`` in ``domain``; ``SkillError`` naming the registered ones."""
        found = self.find(name, domain)
        if found is None:
            known = ", ".join(sorted(self.entries)) or "none"
            where = f" in domain {domain}" if domain else ""
            raise SkillError(f"no skill for action {name}{where} (registered: {known})")
        return self.entries[found].item

    def missing(self, names: frozenset[str], domain: str) -> list[str]:
        """The actions among ``names`` that no skill serves in ``domain``."""
        return sorted(n for n in names if self.find(n, domain) is None)

    def where(self, name: str, domain: str | None = None) -> str:
        """Which plugin and distribution provide the skill for ``name`` (in ``domain``)."""
        found = self.find(name, domain)
        if found is None:
            return "no plugin"
        entry = self.entries[found]
        return f"plugin {entry.plugin} ({entry.distribution})"

    def listing(self) -> list[dict[str, str]]:
        rows = []
        for registered, entry in sorted(self.entries.items()):
            domain, _, name = registered.rpartition("/")
            rows.append({"skill": name, "domain": domain or "*", "plugin": entry.plugin,
                         "distribution": entry.distribution})
        return rows
