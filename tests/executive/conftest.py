"""Fixtures of the executive's tests: the joinery-blocks distribution installed as a user would, one
local Ray per test module that runs calls on it, and a record of the Clusters a test entered."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from joinery.executive.cluster import Cluster, ClusterOptions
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


@pytest.fixture(scope="module")
def module_ray(hermetic_caches) -> Iterator[Cluster]:
    """A local Ray of two CPUs for the whole module, shut down at its end: the module's Clusters
    use it instead of starting their own (seconds each). Started after ``hermetic_caches``, so its
    workers, which inherit the environment Ray started in, see the session's models and caches."""
    with Cluster(ClusterOptions(workers=2)) as cluster:
        yield cluster


@pytest.fixture
def entered(monkeypatch) -> list[Cluster]:
    """The Clusters entered during the test (input refused before Ray starts enters none)."""
    clusters: list[Cluster] = []
    enter = Cluster.__enter__

    def recorded(cluster: Cluster) -> Cluster:
        clusters.append(cluster)
        return enter(cluster)

    monkeypatch.setattr(Cluster, "__enter__", recorded)
    return clusters
