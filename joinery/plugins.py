"""Loading plugins: one pluggy manager per entry-point group, each plugin isolated.

A ``PluginHost`` collects the items (skills, domains) that plugins register through
their hook's ``register`` callback, by name. Discovery never lets one plugin take
the others down: a plugin that fails to import (or exits at import), whose hook
raises, that registers something of the wrong kind, or whose name clashes with
another, is reported once by plugin and distribution in ``load_errors`` and left
out whole (what it registered before failing is taken back); the built-ins and the
other plugins still load. The built-ins (the entry points of Joinery's own distribution)
load first, so a plugin can never replace one: a name that clashes with a built-in is
the plugin's problem, whatever its entry point is called.
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Iterable
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Generic, Protocol, Self, TypeVar

import pluggy

from joinery import hookspecs
from joinery.errors import JoineryError

log = logging.getLogger(__name__)


class Named(Protocol):
    """What every registered item has: the name it is registered under by default."""

    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=Named)


@dataclass(frozen=True)
class Entry(Generic[T]):
    """A registered item and where it comes from."""

    item: T
    plugin: str
    distribution: str


BUILT_IN = "joinery"
"""The distribution whose entry points are the built-ins."""


def installed(group: str) -> list[EntryPoint]:
    """The entry points of ``group`` in every installed distribution: the built-ins first, then
    the others by name."""
    return sorted(entry_points(group=group), key=lambda e: (_distribution(e) != BUILT_IN, e.name))


def _distribution(ep: EntryPoint) -> str:
    return ep.dist.name if ep.dist else "?"


class PluginHost(Generic[T]):
    """Items of one kind by name, registered by the plugins of one entry-point group.

    Subclasses set ``group`` (entry-point group), ``kind`` (what an item is called in
    messages), ``hook`` (the registration hook's name), ``specs`` (the class that specifies
    it) and ``error`` (the error raised for misuse), and say what a valid item is in ``invalid``.
    """

    group: str
    kind: str
    hook: str
    specs: type
    error: type[JoineryError] = JoineryError

    def __init__(self) -> None:
        self.manager = pluggy.PluginManager(hookspecs.PROJECT)
        self.manager.add_hookspecs(self.specs)
        self.entries: dict[str, Entry[T]] = {}
        self.load_errors: list[str] = []
        self.plugins: dict[str, str] = {}
        """Registered plugin names and their distributions."""

    def invalid(self, item: object) -> str | None:
        """Why ``item`` is not a valid item (None: it is)."""
        raise NotImplementedError

    def keys_of(self, item: T) -> tuple[str, ...]:
        """The names an item is registered under (default: its ``name``)."""
        return (str(item.name),)

    @classmethod
    def discover(cls, blocked: Iterable[str] = ()) -> Self:
        """A host with every installed plugin of the group except ``blocked`` (names); never raises."""
        host = cls()
        host.load_installed(blocked)
        return host

    def load_installed(self, blocked: Iterable[str] = ()) -> None:
        """Load every installed plugin of the group except ``blocked``; problems go to ``load_errors``."""
        blocked = set(blocked)
        for ep in installed(self.group):
            if ep.name in blocked:
                continue
            distribution = _distribution(ep)
            where = f"{self.kind} plugin {ep.name} ({ep.value}, distribution {distribution})"
            try:
                plugin = ep.load()
            except (Exception, SystemExit) as exc:  # a broken plugin is reported, the rest still load
                self._report(f"{where} failed to import: {type(exc).__name__}: {exc}")
                continue
            try:
                self.add(plugin, ep.name, distribution)
            except (Exception, SystemExit) as exc:
                self._report(f"{where} was left out: {exc}")

    def _report(self, message: str) -> None:
        log.info("%s", message)  # the command shows load_errors once
        self.load_errors.append(message)

    def add(self, plugin: object, name: str, distribution: str = "local") -> None:
        """Register a plugin object or module (or its dotted name) and collect its items.

        Raises ``error`` naming the plugin when it cannot be imported, is registered
        twice, registers an invalid item or one whose name is taken; nothing of it
        stays registered then.
        """
        if isinstance(plugin, str):
            try:
                plugin = importlib.import_module(plugin)
            except (Exception, SystemExit) as exc:
                raise self.error(f"{self.kind} plugin {name} ({plugin}, distribution {distribution}) "
                                 f"failed to import: {exc}") from exc
        if name in self.plugins:
            raise self.error(f"two {self.kind} plugins named {name}: distributions {self.plugins[name]} "
                             f"and {distribution}")
        if self.manager.is_registered(plugin):
            other = self.manager.get_name(plugin)
            raise self.error(f"{self.kind} plugin {name} ({distribution}) is the plugin {other} "
                             f"({self.plugins.get(str(other), '?')}) again")
        self.manager.register(plugin, name=name)
        added: list[str] = []
        try:
            self.manager.check_pending()

            def register(item: T) -> None:
                problem = self.invalid(item)
                if problem:
                    raise self.error(f"plugin {name} registered {item!r}, which is not a {self.kind} ({problem})")
                for key in self.keys_of(item):
                    if key in self.entries:
                        other = self.entries[key]
                        raise self.error(f"two {self.kind}s named {key}: plugin {other.plugin} "
                                         f"({other.distribution}) and plugin {name} ({distribution})")
                    self.entries[key] = Entry(item, name, distribution)
                    added.append(key)

            for impl in getattr(self.manager.hook, self.hook).get_hookimpls():
                if impl.plugin_name == name:
                    impl.function(register=register)
        except BaseException:
            for key in added:
                del self.entries[key]
            self.manager.unregister(name=name)
            raise
        self.plugins[name] = distribution

    def get(self, name: str) -> T:
        """The item registered as ``name``; ``error`` naming the registered ones otherwise."""
        try:
            return self.entries[name].item
        except KeyError:
            known = ", ".join(sorted(self.entries)) or "none"
            raise self.error(f"no {self.kind} {name} (registered: {known})") from None

    def origin(self, name: str) -> str:
        """``name`` with the plugin and distribution it comes from, for messages."""
        entry = self.entries.get(name)
        where = f"plugin {entry.plugin}, distribution {entry.distribution}" if entry else "not registered"
        return f"{self.kind} {name} ({where})"

    def listing(self) -> list[dict[str, str]]:
        """Every item with its plugin and distribution, sorted by name."""
        return [{self.kind: n, "plugin": e.plugin, "distribution": e.distribution}
                for n, e in sorted(self.entries.items())]
