"""Fixtures of the executive's tests: the joinery-blocks distribution installed as a user would."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.executive.blocks import FIXTURE
from tests.plugins import imported, install


@pytest.fixture(scope="session")
def blocks_site(tmp_path_factory) -> Path:
    """A directory holding the installed fixture distribution (its dist-info included)."""
    return install(FIXTURE, tmp_path_factory)


@pytest.fixture
def blocks(blocks_site, monkeypatch):
    """The fixture distribution on ``sys.path`` for one test; its modules are forgotten afterwards."""
    yield from imported(blocks_site, "joinery_blocks", ("cell", "planning", "plugin", "skills", "world"), monkeypatch)
