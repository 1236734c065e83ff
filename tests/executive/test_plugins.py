"""Skill plugins: entry-point discovery, broken and clashing plugins, unknown actions, the example plugin."""

from __future__ import annotations

import importlib.metadata
from importlib.metadata import EntryPoint

import pluggy
import pytest

import joinery.plugins as plugin_loading
from joinery.errors import SkillError
from joinery.hookspecs import hookimpl
from joinery.skills.api import Skill, SkillCall, SkillOutcome
from joinery.skills.registry import GROUP, SkillRegistry


class Noop:
    def __init__(self, name: str) -> None:
        self.name = name

    def run(self, context, call):
        yield
        return SkillOutcome(True)


class Provides:
    """An inline plugin registering skills by name."""

    def __init__(self, *names: str) -> None:
        self.names = names

    @hookimpl
    def joinery_register_skills(self, register):
        for name in self.names:
            register(Noop(name))


@pytest.fixture
def example():
    try:
        importlib.metadata.distribution("joinery-example-skill")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("plugins/joinery-example-skill is not installed (install.sh installs it)")
    import joinery_example_skill

    return joinery_example_skill


def with_entry_points(monkeypatch, *extra: EntryPoint) -> None:
    real = plugin_loading.entry_points

    def fake(group):
        assert group == GROUP
        return [*real(group=group), *extra]

    monkeypatch.setattr(plugin_loading, "entry_points", fake)


def test_discover_finds_the_example_skill_through_its_entry_point(example):
    registry = SkillRegistry.discover()
    listed = {"skill": "wait", "domain": "*", "plugin": "example", "distribution": "joinery-example-skill"}
    assert listed in registry.listing()
    assert isinstance(registry.get("wait"), example.WaitSkill)
    assert registry.load_errors == []


def test_blocked_entry_points_are_not_loaded(example):
    assert "wait" not in {e["skill"] for e in SkillRegistry.discover(blocked=["example"]).listing()}


def test_wait_yields_once_per_control_period_and_succeeds(example):
    skill = example.WaitSkill()
    assert isinstance(skill, Skill)
    for args, periods in (((), 1), (("3",), 3), (("0",), 0)):
        run = skill.run(None, SkillCall("wait", args))
        yielded = 0
        with pytest.raises(StopIteration) as stop:
            while True:
                next(run)
                yielded += 1
        assert yielded == periods
        assert stop.value.value == SkillOutcome(True, f"waited {periods} control period(s)", {"periods": periods})


@pytest.mark.parametrize("arg", ["soon", "-2"])
def test_wait_with_a_bad_count_fails_without_waiting(example, arg):
    with pytest.raises(StopIteration) as stop:
        next(example.WaitSkill().run(None, SkillCall("wait", (arg,))))
    assert stop.value.value.success is False
    assert f"wait({arg})" in stop.value.value.message


def test_a_plugin_that_fails_to_import_is_reported_by_name(monkeypatch):
    with_entry_points(monkeypatch, EntryPoint("broken", "nonexistent.module", GROUP))
    registry = SkillRegistry.discover()
    assert len(registry.load_errors) == 1
    message = registry.load_errors[0]
    assert "skill plugin broken" in message and "nonexistent.module" in message and "failed to import" in message


def test_adding_a_module_that_does_not_exist_names_it():
    with pytest.raises((SkillError, ImportError), match="nonexistent"):
        SkillRegistry().add("nonexistent.module", "broken")


def test_two_plugins_with_one_skill_name_are_refused_naming_both():
    registry = SkillRegistry()
    registry.add(Provides("wait", "pick"), "first", "dist-one")
    with pytest.raises(SkillError) as caught:
        registry.add(Provides("wait"), "second", "dist-two")
    message = str(caught.value)
    assert "two skills named wait" in message
    assert "first (dist-one)" in message and "second (dist-two)" in message


def test_a_third_party_skill_cannot_shadow_an_installed_one(example):
    registry = SkillRegistry.discover()
    with pytest.raises(SkillError, match="plugin example .joinery-example-skill. and plugin mine"):
        registry.add(Provides("wait"), "mine")


def test_an_unknown_action_is_named():
    registry = SkillRegistry()
    registry.add(Provides("pick"), "inline")
    with pytest.raises(SkillError, match=r"no skill for action unknown \(registered: pick\)"):
        registry.get("unknown")


def test_registering_something_that_is_not_a_skill_is_refused():
    class Bad:
        @hookimpl
        def joinery_register_skills(self, register):
            register(object())

    with pytest.raises(SkillError, match="plugin bad registered"):
        SkillRegistry().add(Bad(), "bad")


def test_a_misspelled_hook_is_caught():
    class Typo:
        @hookimpl
        def joinery_register_skill(self, register):
            register(Noop("x"))

    with pytest.raises(pluggy.PluginValidationError, match="joinery_register_skill"):
        SkillRegistry().add(Typo(), "typo")


def _module(monkeypatch, name: str, source: str) -> None:
    """An importable module ``name`` made from ``source`` (for entry points to point at)."""
    import sys
    import types

    module = types.ModuleType(name)
    exec(compile(source, name, "exec"), module.__dict__)
    monkeypatch.setitem(sys.modules, name, module)


RAISES = """
from joinery.hookspecs import hookimpl
@hookimpl
def joinery_register_skills(register):
    raise RuntimeError("broken on purpose")
"""
HALF = """
from joinery.hookspecs import hookimpl
class Noop:
    name = "half_registered"
    def run(self, context, call):
        yield
@hookimpl
def joinery_register_skills(register):
    register(Noop())
    register(object())
"""
CLASH = """
from joinery.hookspecs import hookimpl
class Move:
    name = "move_f"
    domains = ("beams",)
    def run(self, context, call):
        yield
@hookimpl
def joinery_register_skills(register):
    register(Move())
"""


def test_each_broken_plugin_is_left_out_alone_and_reported_by_name(monkeypatch):
    _module(monkeypatch, "raises_plugin", RAISES)
    _module(monkeypatch, "half_plugin", HALF)
    _module(monkeypatch, "clash_plugin", CLASH)

    class Exits:
        name, value, dist = "exits", "exits_plugin", None

        def load(self):
            raise SystemExit(1)

    with_entry_points(monkeypatch, EntryPoint("raises", "raises_plugin", GROUP),
                      EntryPoint("half", "half_plugin", GROUP), EntryPoint("zclash", "clash_plugin", GROUP), Exits())  # type: ignore[arg-type]
    registry = SkillRegistry.discover()
    errors = "\n".join(registry.load_errors)
    assert len(registry.load_errors) == 4, errors
    assert "skill plugin raises (raises_plugin" in errors and "broken on purpose" in errors
    assert "skill plugin half (half_plugin" in errors and "not a skill" in errors
    assert "skill plugin zclash (clash_plugin" in errors and "two skills named beams/move_f" in errors
    assert "skill plugin exits (exits_plugin" in errors and "SystemExit" in errors
    assert "half_registered" not in registry.entries  # taken back with its plugin
    assert registry.entries["beams/move_f"].plugin == "beams"  # the built-ins still load


def test_a_skill_for_one_domain_serves_it_before_a_skill_for_every_domain():
    class Scoped(Noop):
        domains = ("blocks",)

    class Both:
        @hookimpl
        def joinery_register_skills(self, register):
            register(Noop("move_f"))
            register(Scoped("move_f"))

    registry = SkillRegistry()
    registry.add(Both(), "both")
    assert isinstance(registry.get("move_f", "blocks"), Scoped)
    assert not isinstance(registry.get("move_f", "beams"), Scoped) and not isinstance(registry.get("move_f"), Scoped)
    assert registry.missing(frozenset({"move_f", "fly"}), "blocks") == ["fly"]
    with pytest.raises(SkillError, match="no skill for action fly in domain blocks"):
        registry.get("fly", "blocks")


def test_one_module_behind_two_entry_points_is_loaded_once():
    from joinery.domains.beams import skills as builtin

    registry = SkillRegistry()
    registry.add(builtin, "builtin")
    with pytest.raises(SkillError, match="skill plugin again .local. is the plugin builtin .local. again"):
        registry.add(builtin, "again")
