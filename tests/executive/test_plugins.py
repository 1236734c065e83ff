"""Skill plugins: entry-point discovery, broken and clashing plugins, unknown actions, the example plugin."""

from __future__ import annotations

import importlib.metadata
from importlib.metadata import EntryPoint

import pluggy
import pytest

import joinery.skills.registry as skill_registry
from joinery.errors import SkillError
from joinery.skills.api import Skill, SkillCall, SkillOutcome
from joinery.skills.hookspecs import hookimpl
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
    real = skill_registry.entry_points

    def fake(group):
        assert group == GROUP
        return [*real(group=group), *extra]

    monkeypatch.setattr(skill_registry, "entry_points", fake)


def test_discover_finds_the_example_skill_through_its_entry_point(example):
    registry = SkillRegistry.discover()
    assert {"skill": "wait", "plugin": "example", "distribution": "joinery-example-skill"} in registry.listing()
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
    assert "two skills for action wait" in message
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
