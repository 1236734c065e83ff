"""Installing a plugin distribution for the tests as a user would (pip), into a temporary
directory the tests put on ``sys.path``, so that ``importlib.metadata`` finds its entry points."""

from __future__ import annotations

import importlib
import shutil
import subprocess
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import ModuleType

import pytest


def install(source: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """pip-install the distribution at ``source`` (a copy: the build leaves nothing there) into
    a fresh directory; return that directory."""
    copy = tmp_path_factory.mktemp(f"{source.name}-source") / source.name
    shutil.copytree(source, copy, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    target = tmp_path_factory.mktemp(f"{source.name}-site")
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                           "--no-index", "--no-deps", "--no-build-isolation", "--target", str(target), str(copy)],
                          capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        pytest.fail(f"pip could not install {source}:\n{done.stdout}\n{done.stderr}")
    return target


def imported(site: Path, package: str, modules: Sequence[str],
             monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """The installed ``package`` (and its ``modules``) importable from ``site`` for one test;
    its modules are forgotten afterwards."""
    monkeypatch.syspath_prepend(str(site))
    for module in modules:
        importlib.import_module(f"{package}.{module}")
    yield sys.modules[package]
    for name in [m for m in sys.modules if m == package or m.startswith(f"{package}.")]:
        del sys.modules[name]
