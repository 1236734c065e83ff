"""Shared fixtures of ``tests/``: where the reference inputs and the shipped data live.

The repository-wide ones (``hermetic_caches``) are in the root ``conftest.py``."""

from __future__ import annotations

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
