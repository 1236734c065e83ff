"""Finding task domains: the plugins of the ``joinery.domains`` entry points, by name.

The beam assembly comes through the same entry point as any third-party domain.
Unknown domains, two domains with one name and broken plugins are reported by name
(see ``joinery.plugins``).
"""

from __future__ import annotations

from collections.abc import Callable

from joinery.errors import DomainError
from joinery.hookspecs import hookspec
from joinery.plugins import PluginHost

from .api import DOMAIN_MEMBERS, Domain, missing

GROUP = "joinery.domains"
DEFAULT = "beams"
"""The domain of a task file without a ``domain`` key."""


class DomainHooks:
    """The hook of ``joinery.domains`` plugins."""

    @hookspec
    def joinery_register_domains(self, register: Callable[[Domain], None]) -> None:
        """Fires once while the domain registry loads a plugin of ``joinery.domains``.

        Call ``register(domain)`` for every task domain the plugin provides; the registry
        rejects a second domain with the same name, naming both plugins. The return value
        is ignored.
        """


class DomainRegistry(PluginHost[Domain]):
    """Task domains by name."""

    group = GROUP
    kind = "domain"
    hook = "joinery_register_domains"
    specs = DomainHooks
    error = DomainError

    def invalid(self, item: object) -> str | None:
        name = getattr(item, "name", None)
        if not isinstance(name, str) or not name:
            return "it needs a name (a non-empty string)"
        keys = getattr(item, "keys", None)
        if not isinstance(keys, tuple) or not all(isinstance(k, str) for k in keys):
            return "its keys must be a tuple of task-file key names"
        absent = missing(item, DOMAIN_MEMBERS)
        if absent:
            return f"it lacks {', '.join(absent)} (domains.api.Domain)"
        return None
