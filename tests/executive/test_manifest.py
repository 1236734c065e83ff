"""The sweep manifest: seeds parsed, states kept across a save and a load, what a resume must share."""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import replace

import pytest

import joinery
from joinery.errors import ConfigError
from joinery.executive.config import load_task
from joinery.executive.episode import EpisodeOutcome
from joinery.executive.manifest import Manifest, SeedState, SweepSpec, code_version
from joinery.executive.sweep import parse_seeds
from tests.conftest import DATA, REPO


@pytest.mark.parametrize(("text", "seeds"), [("0-4", (0, 1, 2, 3, 4)), ("7", (7,)),
                                             ("0-2,5, 9-10,1", (0, 1, 2, 5, 9, 10))])
def test_seeds_are_ranges_and_lists(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(("text", "problem"), [("5-3", "runs backwards"), ("a-b", "expected seeds"),
                                               ("-1", "expected seeds"), ("1,,2", "expected seeds")])
def test_bad_seeds_are_refused(text, problem):
    with pytest.raises(ConfigError, match=problem):
        parse_seeds(text)


@pytest.fixture
def task_copy(tmp_path):
    """D1's task file beside a copy of its assembly file (so that the test may change it)."""
    shutil.copy(DATA / "d1.xml", tmp_path / "d1.xml")
    text = (DATA / "tasks" / "d1.yaml").read_text()
    (tmp_path / "d1.yaml").write_text(text.replace("../d1.xml", "d1.xml").replace("../ramp_beams.xml",
                                                                                  str(DATA / "ramp_beams.xml")))
    return tmp_path / "d1.yaml"


def test_the_spec_changes_with_the_faults_and_with_a_file_the_task_names(task_copy):
    config = load_task(task_copy)
    spec = SweepSpec.of(config)
    assert spec == SweepSpec.of(replace(config, seed=5, output=task_copy.parent / "elsewhere"))
    assert spec == SweepSpec.of(load_task(task_copy.parent / ".." / task_copy.parent.name / "d1.yaml"))  # named so
    assert spec.differences(SweepSpec.of(replace(config, faults={"fasten": 0.3}))) == [
        "faults {'fasten': 0.3} differ from the sweep's {}"]
    xml = task_copy.parent / "d1.xml"
    xml.write_text(xml.read_text() + "\n")
    changed = spec.differences(SweepSpec.of(load_task(task_copy)))
    assert len(changed) == 1 and "or a file it names changed since the sweep began" in changed[0]


def test_states_survive_a_save_and_a_load(tmp_path, task_copy):
    manifest = Manifest(spec=SweepSpec.of(load_task(task_copy)), code_version="1.0")
    manifest.include([0, 1, 2, 3])
    for seed in (0, 1, 2):
        manifest.started(seed)
    manifest.ended(0, EpisodeOutcome(seed=0, summary={"status": "complete"}))
    manifest.ended(1, EpisodeOutcome(seed=1, error="RuntimeError: boom", traceback="..."))
    manifest.save(tmp_path)
    back = Manifest.load(tmp_path, "1.0")
    assert back.seeds == manifest.seeds and back.spec == manifest.spec
    assert [back.seeds[s].state for s in range(4)] == [SeedState.COMPLETE, SeedState.FAILED, SeedState.RUNNING,
                                                       SeedState.PENDING]
    assert back.to_run(range(4)) == [1, 2, 3]  # failed, running when the sweep was killed, pending
    back.interrupted()
    assert back.seeds[2].state is SeedState.PENDING and back.seeds[2].note == "interrupted (Ctrl-C)"
    assert back.seeds[2].attempts == 1 and back.counts()["complete"] == 1
    assert json.loads((tmp_path / "manifest.json").read_text())["counts"]["running"] == 1
    assert not list(tmp_path.glob(".*partial"))


def test_an_unreadable_manifest_is_named(tmp_path):
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(ConfigError, match="(?s)manifest.json: 1 problem.*not a readable sweep manifest"):
        Manifest.load(tmp_path, "1.0")


def test_the_code_version_names_the_commit_of_a_checkout():
    version = code_version()
    assert version.startswith(joinery.__version__)
    if (REPO / ".git").exists():
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        assert version.split("+")[1].removesuffix("-dirty") == head
