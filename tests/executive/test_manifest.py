"""The sweep manifest: seeds parsed and bounded, states kept across its log and a load, a torn log line, every
malformed manifest refused by key, what a resume must share."""

from __future__ import annotations

import json
import shutil
import subprocess
from dataclasses import replace

import pytest

import joinery
from joinery.errors import ConfigError
from joinery.executive.cli import main
from joinery.executive.config import load_task
from joinery.executive.episode import EpisodeOutcome
from joinery.executive.manifest import Manifest, SeedState, SweepSpec, code_version
from joinery.executive.sweep import parse_seeds
from tests.conftest import DATA, REPO

D1 = DATA / "tasks" / "d1.yaml"


@pytest.mark.parametrize(("text", "seeds"), [("0-4", (0, 1, 2, 3, 4)), ("7", (7,)),
                                             ("0-2,5, 9-10,1", (0, 1, 2, 5, 9, 10))])
def test_seeds_are_ranges_and_lists(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize(("text", "problem"), [("5-3", "runs backwards"), ("a-b", "expected seeds"),
                                               ("-1", "expected seeds"), ("1,,2", "expected seeds")])
def test_bad_seeds_are_refused(text, problem):
    with pytest.raises(ConfigError, match=problem):
        parse_seeds(text)


@pytest.mark.parametrize(("text", "count"), [("0-10000000", 10000001), ("0-999999999999999999", 10**18),
                                             ("0-60000,50000-150000", 150001)])
def test_more_seeds_than_a_sweep_holds_are_refused_before_any_is_made(text, count):
    with pytest.raises(ConfigError, match=f"{count} seeds, more than a sweep holds \\(at most 100000\\)"):
        parse_seeds(text)
    assert len(parse_seeds("0-60000,50000-99999")) == 100000  # overlaps count once
    with pytest.raises(ConfigError, match="expected seeds"):
        parse_seeds("1" * 5000)  # no number of 5000 digits is made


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


def _summary(seed: int, status: str = "complete") -> dict:
    return {"status": status, "completion": 1.0, "replans": 0, "failures": {}, "sim_seconds": 90.0,
            "wall_seconds": 9.0, "seed": seed}


def test_each_change_is_a_line_of_the_log_and_the_manifest_is_written_whole_only_at_the_ends(tmp_path, task_copy):
    manifest = Manifest(spec=SweepSpec.of(load_task(task_copy)), code_version="1.0")
    manifest.include([0, 1, 2, 3])
    killed = tmp_path / "killed"
    with manifest.recording(tmp_path / "sweep"):
        written = (tmp_path / "sweep" / "manifest.json").read_text()
        for seed in (0, 1, 2):
            manifest.started(seed)
        manifest.ended(0, EpisodeOutcome(seed=0, summary=_summary(0)))
        manifest.ended(1, EpisodeOutcome(seed=1, error="RuntimeError: boom", traceback="..."))
        assert (tmp_path / "sweep" / "manifest.json").read_text() == written  # not once per episode
        assert len((tmp_path / "sweep" / "manifest.jsonl").read_text().splitlines()) == 5
        shutil.copytree(tmp_path / "sweep", killed)  # what a sweep killed now leaves
    assert sorted(p.name for p in (tmp_path / "sweep").iterdir()) == ["manifest.json"]  # the log is in it
    for directory in (tmp_path / "sweep", killed):
        back = Manifest.load(directory, "1.0")
        assert back.seeds == manifest.seeds and back.spec == manifest.spec
    assert [back.seeds[s].state for s in range(4)] == [SeedState.COMPLETE, SeedState.FAILED, SeedState.RUNNING,
                                                       SeedState.PENDING]
    assert back.to_run(range(4)) == [1, 2, 3]  # failed, running when the sweep was killed, pending
    back.interrupted("SIGTERM")
    assert back.seeds[2].state is SeedState.PENDING and back.seeds[2].note == "interrupted (SIGTERM)"
    assert back.seeds[2].attempts == 1 and back.counts()["complete"] == 1
    assert json.loads((tmp_path / "sweep" / "manifest.json").read_text())["counts"]["running"] == 1
    assert not list((tmp_path / "sweep").glob(".*partial"))


def test_a_torn_last_line_is_dropped_and_any_other_bad_line_is_named(tmp_path, task_copy, caplog):
    manifest = Manifest(spec=SweepSpec.of(load_task(task_copy)), code_version="1.0")
    manifest.include([0, 1])
    with manifest.recording(tmp_path / "sweep"):
        manifest.started(0)
        manifest.started(1)
        shutil.copytree(tmp_path / "sweep", tmp_path / "killed")
    log = tmp_path / "killed" / "manifest.jsonl"
    lines = log.read_text().splitlines(keepends=True)
    log.write_text("".join(lines) + lines[0][:25])  # killed as it wrote a third line
    back = Manifest.load(tmp_path / "killed", "1.0")
    assert [back.seeds[s].state for s in (0, 1)] == [SeedState.RUNNING, SeedState.RUNNING]
    assert f"{log}: line 3 was torn as it was written: dropped" in caplog.text
    log.write_text(lines[0] + "[1]\n" + lines[1])
    with pytest.raises(ConfigError, match=r"(?s)jsonl line 2: 1 problem.*expected a JSON object, found a list"):
        Manifest.load(tmp_path / "killed", "1.0")
    log.write_text(lines[0] + lines[1].replace('"running"', '"runing"'))
    with pytest.raises(ConfigError, match=r"(?s)manifest.jsonl line 2: 1 problem.*key entry.state: expected "
                                          r"'pending', 'running', .* found 'runing'"):
        Manifest.load(tmp_path / "killed", "1.0")


def test_an_unreadable_manifest_is_named(tmp_path):
    (tmp_path / "manifest.json").write_text("{not json")
    with pytest.raises(ConfigError, match="(?s)manifest.json: 1 problem.*not a readable sweep manifest"):
        Manifest.load(tmp_path, "1.0")


def _good() -> dict:
    """A manifest as a sweep writes it: seed 0 complete, seed 1 pending."""
    config = load_task(D1)
    spec = SweepSpec.of(replace(config, simulation=replace(config.simulation, gif=False)))
    manifest = Manifest(spec=spec, code_version="1.0")
    manifest.include([0, 1])
    manifest.started(0)
    manifest.ended(0, EpisodeOutcome(seed=0, summary=_summary(0)))
    return manifest.as_dict()


def _seed0(data: dict, **changes) -> dict:
    data["seeds"]["0"] |= changes
    return data


@pytest.mark.parametrize(("change", "problem"), [
    (lambda d: [d], "not a sweep manifest: expected a JSON object, found a list"),
    (lambda d: None, "not a sweep manifest: expected a JSON object, found null"),
    (lambda d: d | {"seeds": [0, 1]}, "key seeds: expected a mapping, found a list"),
    (lambda d: d | {"seeds": {"0": 7}}, "key seeds.0: expected a mapping, found an integer (7)"),
    (lambda d: d | {"seeds": {"x1": {}}}, "key seeds: seeds are numbers 0 and up, found 'x1'"),
    (lambda d: {k: v for k, v in d.items() if k != "code_version"}, "key code_version is missing"),
    (lambda d: d | {"format": 9}, "key format: expected 1 or 2, found 9"),
    (lambda d: _seed0(d, attempts="x"), "key seeds.0.attempts: expected an integer, found a string ('x')"),
    (lambda d: _seed0(d, state="done"), "key seeds.0.state: expected 'pending', 'running', "),
    (lambda d: _seed0(d, outcome=d["seeds"]["0"]["outcome"] | {"summary": {}}),
     "key seeds.0.outcome: the summary lacks status, completion, replans, failures, sim_seconds, wall_seconds"),
    (lambda d: _seed0(d, outcome=None), "key seeds.0: a complete seed needs the outcome of a run that ended so, "
                                        "found no outcome"),
    (lambda d: _seed0(d, state="failed"), "key seeds.0: a failed seed needs an outcome that holds its error"),
])
def test_a_manifest_of_the_wrong_shape_is_refused_naming_the_file_and_key_before_ray_starts(tmp_path, capsys,
                                                                                              change, problem):
    import ray

    out = tmp_path / "sweep"
    out.mkdir()
    (out / "manifest.json").write_text(json.dumps(change(_good())))
    assert main(["sweep", str(D1), "--resume", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert f"error: {out / 'manifest.json'}: " in error and problem in error and "Traceback" not in error
    assert not ray.is_initialized()


def test_the_manifest_as_a_sweep_writes_it_is_read_back(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps(_good()))
    assert Manifest.load(tmp_path, "1.0").counts() == {"pending": 1, "running": 0, "complete": 1, "incomplete": 0,
                                                       "error": 0, "failed": 0}


def test_the_code_version_names_the_commit_of_a_checkout():
    version = code_version()
    assert version.startswith(joinery.__version__)
    if (REPO / ".git").exists():
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        assert version.split("+")[1].removesuffix("-dirty") == head
