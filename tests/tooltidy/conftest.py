"""The joinery-tooltidy distribution installed like a third-party plugin, once per session.

``plugins/joinery-tooltidy`` is pip-installed (``--no-deps --no-build-isolation --target``)
into a temporary directory that each test puts on ``sys.path`` (as
``tests/executive/test_domain_plugin.py`` does for the blocks fixture); its modules are
forgotten after the test.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.plugins import imported, install

SOURCE = Path(__file__).resolve().parents[2] / "plugins" / "joinery-tooltidy"
TASKS = SOURCE / "tasks"
MODULES = tuple(sorted(p.stem for p in (SOURCE / "joinery_tooltidy").glob("*.py") if p.stem != "__init__"))
"""Every module of the package, imported for each test (``tooltidy.world``, ``tooltidy.skills``, ...)."""


@pytest.fixture(scope="session")
def tooltidy_site(tmp_path_factory) -> Path:
    return install(SOURCE, tmp_path_factory)


@pytest.fixture
def tooltidy(tooltidy_site, monkeypatch):
    """The installed package (``joinery_tooltidy``), every module imported, on ``sys.path`` for one test."""
    yield from imported(tooltidy_site, "joinery_tooltidy", MODULES, monkeypatch)
