"""Trees from YAML: structure of the default tree and clear errors for bad descriptions."""

from __future__ import annotations

from dataclasses import replace

import py_trees
import pytest

from joinery.executive.config import TaskConfig
from joinery.executive.tree import build_tree
from joinery.errors import ConfigError
from tests.conftest import DATA


def _config(tree=None) -> TaskConfig:
    config = TaskConfig.for_assembly(DATA / "d1.xml", DATA / "ramp_beams.xml")
    return config if tree is None else replace(config, tree=tree)


def test_default_tree_is_replan_around_observe_plan_execute():
    tree = build_tree(_config())
    root = tree.root
    assert isinstance(root, py_trees.decorators.Retry)
    assert root.num_failures == _config().max_replans + 1
    sequence = root.decorated
    assert isinstance(sequence, py_trees.composites.Sequence)
    assert [c.name for c in sequence.children] == ["Observe", "Plan", "Execute"]
    text = py_trees.display.unicode_tree(root)
    assert "Replan" in text and "Execute" in text


@pytest.mark.parametrize(("yaml_text", "message"), [
    ("sequence: {children: [{dance: {}}]}", "unknown node type 'dance'"),
    ("sequence: {children: []}", "children must be a non-empty list"),
    ("retry: {attempts: 2}", "a decorator needs a child"),
    ("retry: {attempts: many, child: {plan: {}}}", "attempts must be a int"),
    ("[1, 2]", "exactly one key"),
])
def test_bad_tree_descriptions_name_the_file_and_the_node(tmp_path, yaml_text, message):
    path = tmp_path / "tree.yaml"
    path.write_text(yaml_text)
    with pytest.raises(ConfigError, match=message) as error:
        build_tree(_config(tree=path))
    assert str(path) in str(error.value)
