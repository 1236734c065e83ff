"""The joinery-tooltidy distribution as a user has it: installed by ``install.sh``.

``install.sh`` installs ``plugins/joinery-tooltidy`` (editable) into the venv, so its entry
points are found like any third party's. Where it is not installed (a bare environment),
it is pip-installed (``--no-deps --no-build-isolation --target``) into a temporary
directory that each test puts on ``sys.path`` (as ``tests/executive/test_domain_plugin.py``
does for the blocks fixture). Either way the package's modules are imported for each test
and forgotten after it. Run from the repository root: the root ``conftest.py`` keeps models
and caches in a temporary directory (``hermetic_caches``), and ``tests.plugins`` and
``tests.perception.helpers`` are the repository's test helpers.
"""

from __future__ import annotations

import importlib
import sys
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import pytest

from tests.plugins import imported, install

SOURCE = Path(__file__).resolve().parents[2]
"""The distribution: ``plugins/joinery-tooltidy``."""
TASKS = SOURCE / "tasks"


def _modules(package: Path) -> tuple[str, ...]:
    """The dotted names of ``package``'s modules and sub-packages, relative to it."""
    names = []
    for path in package.rglob("*.py"):
        parts = path.relative_to(package).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        if parts:
            names.append(".".join(parts))
    return tuple(sorted(names))


MODULES = _modules(SOURCE / "joinery_tooltidy")
"""Every module of the package, imported for each test (``tooltidy.cell.world``, ``tooltidy.skills``, ...)."""


def _installed() -> bool:
    try:
        distribution("joinery-tooltidy")
    except PackageNotFoundError:
        return False
    return True


@pytest.fixture(scope="session")
def tooltidy_site(tmp_path_factory) -> Path | None:
    """None when the distribution is installed, else the temporary directory it was installed into."""
    return None if _installed() else install(SOURCE, tmp_path_factory)


@pytest.fixture
def tooltidy(tooltidy_site, monkeypatch):
    """The package (``joinery_tooltidy``), every module imported, for one test."""
    if tooltidy_site is not None:
        yield from imported(tooltidy_site, "joinery_tooltidy", MODULES, monkeypatch)
        return
    for module in MODULES:
        importlib.import_module(f"joinery_tooltidy.{module}")
    yield sys.modules["joinery_tooltidy"]


@pytest.fixture
def default_models(tooltidy):
    """The default identifier, prepared as a run prepares it before its tree starts (loaded from the
    models directory, trained there first when missing): what the skills' own looks perceive with."""
    tooltidy.skills.looking.prepare_models(())
