"""The joinery-blocks fixture distribution (``tests/fixtures/joinery-blocks``): a small third-party
task domain for tests of the executive; the fixtures ``blocks_site`` and ``blocks`` are in
``conftest.py``."""

from __future__ import annotations

from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import joinery.plugins as plugin_loading
from joinery.executive.config import Overrides, TaskConfig, load_task

FIXTURE = Path(__file__).resolve().parent.parent / "fixtures" / "joinery-blocks"
STACK = FIXTURE / "tasks" / "stack.yaml"
DISTRIBUTION = "joinery-blocks"
SKILLS = ("move_f", "pick_up_f", "putdown_f")


def with_entry_points(monkeypatch: pytest.MonkeyPatch, *extra: EntryPoint) -> None:
    """Add entry points to what the plugin hosts see installed."""
    real = plugin_loading.entry_points

    def fake(group):
        return [*real(group=group), *(e for e in extra if e.group == group)]

    monkeypatch.setattr(plugin_loading, "entry_points", fake)


def stack_config(tmp_path: Path, **overrides) -> TaskConfig:
    return load_task(STACK, Overrides(out=tmp_path, **overrides))
