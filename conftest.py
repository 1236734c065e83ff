"""Fixtures of every test the repository runs (``tests/`` and each plugin distribution's ``tests/``)."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def hermetic_caches(tmp_path_factory):
    """Models and caches of the whole session (and of the commands it starts) in a temporary
    directory, never the user's home: ``$JOINERY_MODELS`` and ``$JOINERY_CACHE``."""
    root = tmp_path_factory.mktemp("home")
    saved = {name: os.environ.get(name) for name in ("JOINERY_MODELS", "JOINERY_CACHE")}
    os.environ["JOINERY_MODELS"], os.environ["JOINERY_CACHE"] = str(root / "models"), str(root / "cache")
    yield root
    for name, value in saved.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value
