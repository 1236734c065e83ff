"""The joinery-tooltidy distribution installed like a third-party plugin, once per session.

``plugins/joinery-tooltidy`` is pip-installed (``--no-deps --no-build-isolation --target``)
into a temporary directory that each test puts on ``sys.path`` (as
``tests/executive/test_domain_plugin.py`` does for the blocks fixture); its modules are
forgotten after the test.
"""

from __future__ import annotations

import importlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2] / "plugins" / "joinery-tooltidy"
TASKS = SOURCE / "tasks"


@pytest.fixture(scope="session")
def tooltidy_site(tmp_path_factory) -> Path:
    source = tmp_path_factory.mktemp("tooltidy-source") / "joinery-tooltidy"
    shutil.copytree(SOURCE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    target = tmp_path_factory.mktemp("tooltidy-site")
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                           "--no-index", "--no-deps", "--no-build-isolation", "--target", str(target), str(source)],
                          capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        pytest.fail(f"pip could not install {source}:\n{done.stdout}\n{done.stderr}")
    return target


@pytest.fixture
def tooltidy(tooltidy_site, monkeypatch):
    """The installed package (``joinery_tooltidy``) on ``sys.path`` for one test."""
    monkeypatch.syspath_prepend(str(tooltidy_site))
    for module in ("plugin", "planning", "scene", "model", "world"):
        importlib.import_module(f"joinery_tooltidy.{module}")
    yield sys.modules["joinery_tooltidy"]
    for name in [m for m in sys.modules if m == "joinery_tooltidy" or m.startswith("joinery_tooltidy.")]:
        del sys.modules[name]
