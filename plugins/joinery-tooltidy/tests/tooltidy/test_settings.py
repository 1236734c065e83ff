"""Tool Tidy task files: the shipped ones read, bad ones refused naming the key."""

from __future__ import annotations

import pytest
import yaml

from joinery.errors import ConfigError

from .conftest import TASKS


def _section(name: str) -> dict:
    data = yaml.safe_load((TASKS / f"{name}.yaml").read_text())
    assert data.pop("domain") == "tooltidy"
    data.pop("seed")
    return data


def _read(tooltidy, section: dict, source: str = "t.yaml"):
    return tooltidy.plugin.TidyDomain().read(section, TASKS, source)


@pytest.mark.parametrize(("name", "stow", "handover"), [
    ("tidy_4", ("screwdriver", "hammer", "spoon", "brush"), ()),
    ("handover_2", (), ("screwdriver", "hammer")),
    ("mixed_5", ("spoon", "brush", "cup"), ("screwdriver", "hammer")),
])
def test_shipped_tasks_read(tooltidy, name, stow, handover):
    settings = _read(tooltidy, _section(name), f"{name}.yaml")
    assert sorted(settings.stow) == sorted(stow) and settings.handover == handover
    assert settings.name == name and settings.as_dict()["tools"] == list(settings.tools)


def test_domain_keys_cover_the_task_files(tooltidy):
    keys = set(tooltidy.plugin.TidyDomain.keys)
    for name in ("tidy_4", "handover_2", "mixed_5"):
        assert set(_section(name)) <= keys


def _problems(tooltidy, **changes) -> list[str]:
    section = {**_section("tidy_4"), **changes}
    with pytest.raises(ConfigError) as caught:
        _read(tooltidy, section)
    return caught.value.problems


@pytest.mark.parametrize(("changes", "key", "words"), [
    ({"tools": ["screwdriver", "wrench", "spoon"]}, "tools[1]", "unknown class 'wrench'"),
    ({"tools": []}, "tools", "empty"),
    ({"tools": ["cup", "spoon"]}, "tools", "3 to 6"),
    ({"tools": ["cup"] * 7}, "tools", "3 to 6"),
    ({"stow": ["cup"]}, "stow", "none"),
    ({"stow": [], "handover": ["hammer", "hammer"]}, "handover", "only 1"),
    ({"stow": ["hammer"], "handover": ["hammer"]}, "stow and handover", "the scene has 1"),
    ({"stow": "some"}, "stow", ""),
    ({"workbench": {"centre": [0.45, -0.27], "size": [0.0, 0.3]}}, "workbench.size", "empty"),
    ({"workbench": {"centre": [0.9, -0.27], "size": [0.3, 0.3]}}, "workbench", "out of reach"),
    ({"board": {"centre": [0.45, -0.27], "size": [0.3, 0.3]}}, "workbench and board", "overlap"),
    ({"board": {"centre": [0.45, 0.27], "size": [0.20, 0.36]}}, "board", "pocket"),
    ({"board": {"centre": [0.45, 0.25], "size": [0.40, 0.10]}}, "board", "depth"),
])
def test_bad_input_names_the_key(tooltidy, changes, key, words):
    problems = _problems(tooltidy, **changes)
    assert any(f"{key}" in p and words in p for p in problems), problems


def test_a_loaded_task_knows_the_board_but_no_tool_before_its_run_looks(tooltidy):
    settings = _read(tooltidy, _section("tidy_4"))
    task = tooltidy.plugin.TidyDomain().load(settings)
    assert len(task.pockets) == 4 and task.skills >= {"look_f", "pick_up_for_f", "stow_f", "hand_over_f"}
    assert task.planning.name.endswith(":unexplored") and task.planning.abstract_goal() == (("perceived", "workbench"),)


def test_discovered_through_the_entry_point(tooltidy):
    from importlib.metadata import entry_points
    found = {ep.name: ep.value for ep in entry_points(group="joinery.domains")}
    assert found.get("tooltidy") == "joinery_tooltidy.plugin"
    skills = {ep.name: ep.value for ep in entry_points(group="joinery.skills")}
    assert skills.get("tooltidy") == "joinery_tooltidy.skills"
