"""Shared fixtures: where the reference inputs and the shipped data live."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"
RAMP = SHARED / "ramp"
DATA = REPO / "domains" / "beams" / "data"

PLANNABLE_RAMP = ["assembly_easy_1", "assembly_easy_2", "assembly_easy_3", "assembly_medium_1",
                  "assembly_medium_2", "assembly_medium_3", "assembly_hard_2"]
"""RAMP assemblies with a valid sequence (hard_1 and hard_3 reuse a joint: bad input)."""


@pytest.fixture(scope="session")
def ramp() -> Path:
    if not RAMP.is_dir():
        pytest.skip("../shared/ramp is not beside the repository")
    return RAMP


@pytest.fixture(scope="session")
def data() -> Path:
    return DATA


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
