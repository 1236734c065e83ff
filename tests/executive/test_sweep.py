"""The sweep's driver on a real local Ray with scripted episodes: what it records of episodes that end,
raise or lose their worker, what a resume runs again (records checked), one sweep at a time per
directory, and the input it refuses before Ray starts (before a Cluster is entered: the module's Ray is up)."""

from __future__ import annotations

import json
import logging
import os
import resource
import shutil
import socket
from dataclasses import replace

import pytest

from joinery.errors import ConfigError
from joinery.executive.cli import main
from joinery.executive.cluster import ClusterOptions
from joinery.executive.config import load_task
from joinery.executive.lock import OutputLock
from joinery.executive.manifest import Manifest, SweepSpec
from joinery.executive.sweep import SweepRequest, run_sweep
from tests.conftest import DATA
from tests.executive.sweep_calls import scripted_episode

pytestmark = pytest.mark.usefixtures("module_ray")

D1 = DATA / "tasks" / "d1.yaml"


def _request(out, seeds, resume=False) -> SweepRequest:
    config = load_task(D1)
    return SweepRequest(config=replace(config, simulation=replace(config.simulation, gif=False)), out=out,
                        seeds=seeds, resume=resume, cluster=ClusterOptions(workers=2))


def _manifest(out) -> dict:
    return json.loads((out / "manifest.json").read_text())


def test_episodes_that_raise_or_lose_their_worker_are_recorded_and_a_resume_reruns_only_the_failed(tmp_path):
    out = tmp_path / "sweep"
    figures = run_sweep(_request(out, (0, 1, 2, 3)), episode=scripted_episode, progress=False)
    seeds = _manifest(out)["seeds"]
    assert {s: e["state"] for s, e in seeds.items()} == {"0": "complete", "1": "failed", "2": "complete",
                                                         "3": "incomplete"}
    failed = seeds["1"]["outcome"]
    assert failed["error"] == "RuntimeError: seed 1: the node lost its disk"
    assert "in scripted_episode" in failed["traceback"] and failed["summary"] is None
    assert (out / "crashed_once").exists() and seeds["2"]["attempts"] == 1  # Ray retried the dead worker's task
    assert figures["ran"] == 3 and figures["complete"] == 2 and figures["failed"][0]["seed"] == 1
    written = json.loads((out / "sweep.json").read_text())
    assert written["figures"] == figures and written["manifest"]["counts"]["failed"] == 1

    again = run_sweep(_request(out, None, resume=True), episode=scripted_episode, progress=False)
    attempts = {s: e["attempts"] for s, e in _manifest(out)["seeds"].items()}
    assert attempts == {"0": 1, "1": 2, "2": 1, "3": 1}  # only the failed seed ran again (and failed again)
    assert again["seeds"] == 4 and again["states"]["failed"] == 1

    more = run_sweep(_request(out, (0, 1, 2, 3, 4, 5), resume=True), episode=scripted_episode, progress=False)
    assert more["seeds"] == 6 and more["complete"] == 4
    assert _manifest(out)["seeds"]["0"]["attempts"] == 1


def test_a_bad_task_file_is_refused_before_ray_starts_and_nothing_is_written(tmp_path, capsys, entered):
    bad = tmp_path / "bad.yaml"
    bad.write_text(D1.read_text().replace("../d1.xml", str(DATA / "d1.xml")).replace(
        "../ramp_beams.xml", str(DATA / "ramp_beams.xml")) + "max_replanz: 3\n")
    out = tmp_path / "sweep"
    assert main(["sweep", str(bad), "--seeds", "0-3", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert f"{bad}: 1 problem" in error and "unknown key max_replanz (did you mean max_replans?)" in error
    assert not out.exists() and not entered


def test_a_cluster_that_cannot_be_reached_leaves_no_sweep_behind(tmp_path, capsys):
    with socket.socket() as free:  # a port nothing listens on
        free.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{free.getsockname()[1]}"
    out = tmp_path / "sweep"
    assert main(["sweep", str(D1), "--seeds", "0-3", "--address", address, "--out", str(out)]) == 2
    assert f"--address {address}: nothing answers there" in capsys.readouterr().err
    assert not out.exists()


def test_an_earlier_sweep_or_other_files_are_never_overwritten(tmp_path, capsys):
    out = tmp_path / "sweep"
    run_sweep(_request(out, (0,)), episode=scripted_episode, progress=False)
    before = (out / "manifest.json").read_text()
    assert main(["sweep", str(D1), "--seeds", "0-3", "--out", str(out)]) == 2
    assert "holds a sweep already: --resume continues it" in capsys.readouterr().err
    assert main(["sweep", str(D1), "--resume", "--faults", "fasten=0.3", "--out", str(out)]) == 2
    assert "cannot resume: faults {'fasten': 0.3} differ from the sweep's {}" in capsys.readouterr().err
    assert (out / "manifest.json").read_text() == before
    other = tmp_path / "notes"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    assert main(["sweep", str(D1), "--seeds", "0", "--out", str(other)]) == 2
    assert "not empty and holds no sweep" in capsys.readouterr().err
    assert sorted(p.name for p in other.iterdir()) == ["mine.txt"]
    with pytest.raises(ConfigError, match="--seeds is needed"):
        run_sweep(_request(tmp_path / "new", None), episode=scripted_episode, progress=False)


def test_a_resume_runs_again_the_seeds_whose_records_are_gone_and_reports_records_it_lacks(tmp_path, caplog):
    out = tmp_path / "sweep"
    run_sweep(_request(out, (0, 2, 3, 4)), episode=scripted_episode, progress=False)
    shutil.rmtree(out / "seed_0")
    (out / "seed_3" / "summary.json").unlink()
    data = _manifest(out)
    del data["seeds"]["4"]  # an entry lost, its record seed_4 still there
    (out / "manifest.json").write_text(json.dumps(data))
    (out / "seed_9").mkdir()
    (out / ".seed_5.lock").touch()  # an episode's lock and running record: not records
    (out / ".seed_5.running-123").mkdir()
    with caplog.at_level(logging.WARNING, logger="joinery.executive.sweep"):
        figures = run_sweep(_request(out, None, resume=True), episode=scripted_episode, progress=False)
    attempts = {s: e["attempts"] for s, e in _manifest(out)["seeds"].items()}
    assert attempts == {"0": 2, "2": 1, "3": 2}  # 2 kept its record; 4 is not the manifest's
    assert figures["seeds"] == 3 and figures["complete"] == 2 and (out / "seed_0" / "summary.json").is_file()
    assert (f"{out}: 2 ended seeds run again, their records are not those the manifest holds: 0 (seed_0/ is "
            "missing), 3 (seed_3/ is unfinished (no readable summary.json))") in caplog.text
    assert f"{out}: 2 records of seeds the manifest does not hold, left as they are" in caplog.text
    assert "seed_4, seed_9" in caplog.text and "seed_5" not in caplog.text


def test_a_sweep_whose_directory_another_sweep_holds_is_refused_naming_it(tmp_path, capsys):
    out = tmp_path / "sweep"
    config = load_task(D1)
    manifest = Manifest(spec=SweepSpec.of(replace(config, simulation=replace(config.simulation, gif=False))),
                        code_version="1.0")
    manifest.include([0])
    out.mkdir()
    manifest.save(out)
    before = (out / "manifest.json").read_text()
    with OutputLock(out):  # what a running sweep holds
        for arguments in (["--seeds", "0-3"], ["--resume"]):
            assert main(["sweep", str(D1), *arguments, "--out", str(out)]) == 2
            error = capsys.readouterr().err
            assert f"output {out} is in use: pid {os.getpid()} (joinery " in error, error
    assert (out / "manifest.json").read_text() == before
    assert not (tmp_path / ".sweep.lock").exists()


def test_more_workers_than_cores_or_more_seeds_than_a_sweep_holds_are_refused_at_once(tmp_path, capsys, entered):
    out = tmp_path / "sweep"
    memory = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert main(["sweep", str(D1), "--seeds", "0-10000000", "--out", str(out)]) == 2
    assert ("--seeds 0-10000000: 10000001 seeds, more than a sweep holds (at most 100000)"
            in capsys.readouterr().err)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - memory < 100 * 1024  # KiB: no seed was made
    assert main(["sweep", str(D1), "--seeds", "0-3", "--workers", "1000", "--out", str(out)]) == 2
    assert "--workers 1000: this machine has" in capsys.readouterr().err
    assert not out.exists() and not entered
