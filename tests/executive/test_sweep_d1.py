"""Sweeps of D1 end to end on a real local Ray: the per-seed results of serial runs, Ctrl-C and resume,
SIGTERM to the driver (a concurrent sweep of its directory refused meanwhile, no process left after). The
in-process sweeps use the module's Ray; the drivers started as commands start their own."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import psutil
import pytest

from joinery.errors import ConfigError
from joinery.executive.cli import main
from joinery.executive.config import load_task
from joinery.executive.manifest import Manifest
from joinery.executive.record import read_events
from joinery.executive.run import run_task
from tests.conftest import DATA, REPO

pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("module_ray")]

D1 = DATA / "tasks" / "d1.yaml"
FAULTS = {"fasten": 0.3}


def _comparable(summary: dict) -> dict:
    """A summary but its wall time and the pose estimates' error figures (open3d's threaded ICP sums
    are not bitwise repeatable, from one serial run to the next too); their counts stay."""
    audit = dict(summary.get("audit", {}))
    estimates = audit.pop("pose_estimates", {})
    audit["pose_estimate_counts"] = {k: estimates.get(k) for k in ("estimates", "unseen")}
    return {k: v for k, v in summary.items() if k not in ("wall_seconds", "audit")} | {"audit": audit}


def _events(directory) -> list[dict]:
    return [{k: v for k, v in e.items() if k not in ("t_wall", "seconds")}
            for e in read_events(directory / "events.jsonl")]


def test_a_two_worker_sweep_gives_each_seed_the_result_of_a_serial_run(tmp_path):
    seeds = (1, 3)
    config = load_task(D1)
    config = replace(config, faults=FAULTS, simulation=replace(config.simulation, gif=False))
    serial = {s: run_task(replace(config, seed=s, output=tmp_path / f"serial_{s}")).as_dict() for s in seeds}
    out = tmp_path / "sweep"
    code = main(["sweep", str(D1), "--seeds", "1,3", "--faults", "fasten=0.3", "--workers", "2", "--out", str(out)])
    manifest = json.loads((out / "manifest.json").read_text())
    swept = {int(s): e["outcome"]["summary"] for s, e in manifest["seeds"].items()}
    assert code == (0 if all(s["status"] == "complete" for s in serial.values()) else 1)
    assert sorted(swept) == list(seeds)
    for seed in seeds:
        assert _comparable(swept[seed]) == _comparable(serial[seed])
        assert _events(out / f"seed_{seed}") == _events(tmp_path / f"serial_{seed}")
    assert serial[1]["failures"] != serial[3]["failures"] or serial[1]["replans"] != serial[3]["replans"]
    assert {e["outcome"]["pid"] for e in manifest["seeds"].values()} != {os.getpid()}  # ran in workers


def _wait_for(predicate, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"not within {seconds} s")
        time.sleep(0.2)


def test_ctrl_c_leaves_a_consistent_manifest_and_resume_runs_only_the_rest(tmp_path):
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "joinery.executive.cli", "sweep", str(D1), "--seeds", "0-1", "--workers", "1",
               "--out", str(out)]
    process = subprocess.Popen(command, cwd=REPO, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)

    def seed_zero_ended() -> bool:  # the manifest as a resume reads it: manifest.json and its log
        try:
            return Manifest.load(out, "test").seeds[0].state == "complete"
        except (ConfigError, KeyError):
            return process.poll() is not None

    try:
        _wait_for(seed_zero_ended, 300)
        time.sleep(2.0)  # seed 1 is under way
        os.killpg(process.pid, signal.SIGINT)  # Ctrl-C at a terminal: the driver's whole process group
        output, _ = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"] == {"pending": 1, "running": 0, "complete": 1, "incomplete": 0, "error": 0, "failed": 0}
    assert manifest["seeds"]["1"]["note"] == "interrupted (Ctrl-C)"
    assert json.loads((out / "sweep.json").read_text())["figures"]["complete"] == 1
    interrupted = json.loads((out / "seed_1" / "summary.json").read_text())
    assert interrupted["reason"] == "interrupted"  # the episode finished its record
    record = (out / "seed_0" / "summary.json").stat().st_mtime_ns

    assert main(["sweep", str(D1), "--resume", "--out", str(out)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert {s: (e["state"], e["attempts"]) for s, e in manifest["seeds"].items()} == {"0": ("complete", 1),
                                                                                       "1": ("complete", 2)}
    assert (out / "seed_0" / "summary.json").stat().st_mtime_ns == record
    assert json.loads((out / "seed_1" / "summary.json").read_text())["reason"] == "the goal is reached"
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "seed_0", "seed_1", "sweep.json"]


def _descendants(pid: int) -> set[psutil.Process]:
    try:
        return set(psutil.Process(pid).children(recursive=True))
    except psutil.NoSuchProcess:
        return set()


def test_sigterm_stops_a_sweep_as_ctrl_c_does_and_leaves_no_process_behind(tmp_path, capsys):
    out = tmp_path / "sweep"
    command = [sys.executable, "-m", "joinery.executive.cli", "sweep", str(D1), "--seeds", "0-1", "--workers", "1",
               "--out", str(out)]
    process = subprocess.Popen(command, cwd=REPO, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
    children: set[psutil.Process] = set()  # the driver's, Ray's daemons and workers among them

    def recording() -> bool:
        children.update(_descendants(process.pid))
        return any(out.glob(".seed_0.running-*")) or process.poll() is not None

    try:
        _wait_for(recording, 300)
        time.sleep(1.0)  # seed 0 is under way
        for arguments in (["--seeds", "0-3"], ["--resume"]):  # a second sweep, or a resume, of the running one
            assert main(["sweep", str(D1), *arguments, "--out", str(out)]) == 2
            assert f"output {out} is in use: pid {process.pid} (joinery sweep {D1})" in capsys.readouterr().err
        children.update(_descendants(process.pid))
        process.send_signal(signal.SIGTERM)  # to the driver alone, as timeout, a scheduler or kill send it
        output, _ = process.communicate(timeout=90)  # the pipe closes: no process holds the driver's output
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 143, output
    assert "terminated (SIGTERM)" in output and "Traceback" not in output and "core dumped" not in output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["counts"] == {"pending": 2, "running": 0, "complete": 0, "incomplete": 0, "error": 0, "failed": 0}
    assert manifest["seeds"]["0"]["note"] == "interrupted (SIGTERM)" and manifest["seeds"]["0"]["attempts"] == 1
    assert json.loads((out / "sweep.json").read_text())["figures"]["states"]["pending"] == 2
    assert json.loads((out / "seed_0" / "summary.json").read_text())["reason"] == "interrupted"
    assert not (out / "manifest.jsonl").exists() and not (tmp_path / ".sweep.lock").exists()
    assert len(children) >= 3  # raylet, GCS, a worker at least
    _wait_for(lambda: not any(p.is_running() and p.status() != psutil.STATUS_ZOMBIE for p in children), 30)
