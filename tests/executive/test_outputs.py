"""Where a run writes: `--out .`, a link, a second command on the same output, stale folders, a full disk."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from joinery.errors import ConfigError
from joinery.executive.cli import main
from joinery.executive.lock import OutputLock, lock_path
from joinery.executive.output import move_into_place, resolved, stale_directories
from tests.executive.blocks import STACK

RECORD = ["completion.png", "events.jsonl", "plan.json", "summary.json"]


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def _entries(path: Path) -> list[str]:
    return sorted(p.name for p in path.iterdir())


def test_out_dot_inside_an_earlier_record_replaces_it_in_place(blocks, tmp_path, monkeypatch):
    out = tmp_path / "runs" / "stack"
    assert main(["run", str(STACK), "--out", str(out)]) == 0
    first = (out / "events.jsonl").read_text()
    monkeypatch.chdir(out)
    assert main(["run", str(STACK), "--out", ".", "--seed", "3"]) == 0
    assert _entries(out) == RECORD and _summary(out)["seed"] == 3
    assert (out / "events.jsonl").read_text() != first
    assert _entries(out.parent) == ["stack"]  # nothing running, set aside or locked is left beside it


def test_out_dot_in_an_empty_directory_takes_the_record(blocks, tmp_path, monkeypatch):
    here = tmp_path / "empty"
    here.mkdir()
    monkeypatch.chdir(here)
    assert main(["run", str(STACK), "--out", "."]) == 0
    assert _entries(here) == RECORD and _summary(here)["status"] == "complete"
    assert _entries(tmp_path) == ["empty"]


def test_out_through_a_link_replaces_the_record_it_points_to_and_keeps_the_link(blocks, tmp_path):
    record = tmp_path / "record"
    assert main(["run", str(STACK), "--out", str(record)]) == 0
    link = tmp_path / "latest"
    link.symlink_to(record)
    assert main(["run", str(STACK), "--out", str(link), "--seed", "2"]) == 0
    assert link.is_symlink() and link.resolve() == record
    assert _summary(record)["seed"] == 2 and _entries(tmp_path) == ["latest", "record"]


def test_the_unfinished_records_of_killed_runs_are_removed_by_the_next_run(blocks, tmp_path, capsys):
    out = tmp_path / "stack"
    stale = tmp_path / ".stack.running-999999"
    stale.mkdir()
    (stale / "events.jsonl").write_text("")
    other = tmp_path / ".other.running-999999"  # another output's: not this run's to remove
    other.mkdir()
    assert main(["run", str(STACK), "--out", str(out)]) == 0
    assert "removing" in capsys.readouterr().out and not stale.exists() and other.exists()


def test_stale_directories_are_those_of_other_processes_of_that_output(tmp_path):
    out = tmp_path / "run"
    for name in (".run.running-12", f".run.running-{os.getpid()}", ".run.running-x", ".runs.running-3",
                 ".run.partial-4"):
        (tmp_path / name).mkdir()
    assert [p.name for p in stale_directories(out, "running")] == [".run.running-12"]


def test_moving_a_record_over_an_earlier_one_replaces_it_whole(tmp_path):
    out, fresh = tmp_path / "run", tmp_path / ".run.running-1"
    out.mkdir()
    (out / "events.jsonl").write_text("old")
    (out / "run.gif").write_text("old gif")
    fresh.mkdir()
    (fresh / "events.jsonl").write_text("new")
    move_into_place(fresh, out)
    assert _entries(tmp_path) == ["run"] and _entries(out) == ["events.jsonl"]
    assert (out / "events.jsonl").read_text() == "new"


def test_resolved_names_the_real_place(tmp_path, monkeypatch):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    monkeypatch.chdir(tmp_path / "link")
    assert resolved(Path(".")) == (tmp_path / "real").resolve()
    assert resolved(tmp_path / "link" / "sub") == (tmp_path / "real" / "sub").resolve()


# -- one command per output ---------------------------------------------------------------


HOLD = """
import sys, time
from pathlib import Path
from joinery.executive.lock import OutputLock
lock = OutputLock(Path(sys.argv[1])).acquire()
print("held", flush=True)
time.sleep(120)
"""


def test_an_output_held_by_another_process_is_refused_naming_it_and_freed_when_it_dies(tmp_path):
    out = tmp_path / "run"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ConfigError, match=f"output {out} is in use: pid {holder.pid} "):
            OutputLock(out).acquire()
    finally:
        holder.kill()  # SIGKILL: no clean-up of its own
        holder.wait()
    with OutputLock(out):
        assert lock_path(out).read_text().startswith(f"pid {os.getpid()} ")
    assert not lock_path(out).exists()


def _env(tmp_path: Path) -> dict[str, str]:
    return {**os.environ, "JOINERY_CACHE": str(tmp_path / "cache"), "JOINERY_MODELS": str(tmp_path / "models")}


def _d1(tmp_path: Path, gif: bool) -> Path:
    data = Path(__file__).resolve().parents[2] / "domains" / "beams" / "data"
    task = tmp_path / "d1.yaml"
    task.write_text(f"assembly: {data / 'd1.xml'}\nbeams: {data / 'ramp_beams.xml'}\nobservation: ground_truth\n"
                    f"simulation:\n  gif: {str(gif).lower()}\n")
    return task


def _children(pid: int) -> list[int]:
    """The processes ``pid`` started (every thread's children)."""
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        found += [int(child) for child in text]
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads child processes from /proc")
def test_sigterm_ends_a_run_as_ctrl_c_does_and_a_second_run_into_its_output_is_refused(tmp_path, capsys):
    task, out = _d1(tmp_path, gif=True), tmp_path / "run"
    joinery = Path(sys.executable).parent / "joinery"
    run = subprocess.Popen([str(joinery), "run", str(task), "--out", str(out)], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, env=_env(tmp_path))
    try:
        lines = [run.stdout.readline() for _ in range(6)]  # the record line, the plan, four actions
        assert lines[0].startswith("record: ") and all(lines)
        children = _children(run.pid)
        assert children, "the GIF is rendered in a process of its own"
        assert main(["run", str(task), "--out", str(out)]) == 2
        assert f"output {out.resolve()} is in use: pid {run.pid} (joinery run " in capsys.readouterr().err
        run.send_signal(signal.SIGTERM)
        rest, err = run.communicate(timeout=120)  # ends: no process left holds the pipes
    finally:
        run.kill()
    assert run.returncode == 143 and err.strip().endswith("terminated (SIGTERM)"), err
    summary = _summary(out)
    assert summary["status"] == "incomplete" and summary["reason"] == "terminated (SIGTERM)"
    assert (out / "run.gif").stat().st_size > 0
    assert [name for name in _entries(tmp_path) if name != "cache"] == ["d1.yaml", "run"]
    deadline = time.monotonic() + 10
    while any(_alive(child) for child in children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(child) for child in children)


def test_a_reader_that_goes_away_stops_no_run_and_the_exit_status_tells_its_end(blocks_site, tmp_path):
    out = tmp_path / "run"
    joinery = Path(sys.executable).parent / "joinery"
    env = {**_env(tmp_path), "PYTHONPATH": str(blocks_site)}  # the blocks distribution, installed there
    run = subprocess.Popen([str(joinery), "run", str(STACK), "--out", str(out)], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, env=env)
    head = [run.stdout.readline() for _ in range(3)]  # as `| head -3` reads, then goes away
    run.stdout.close()
    err = run.stderr.read().decode()
    assert run.wait(timeout=300) == 0, err
    assert all(head) and "Traceback" not in err
    summary = _summary(out)
    assert summary["status"] == "complete" and summary["actions_executed"] > 3


# -- a full disk ---------------------------------------------------------------------------


def _mount_tmpfs(path: Path, pages: int) -> None:
    path.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={pages * 4096}", "tmpfs", str(path)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")


def _pages(path: Path) -> int:
    return -(-path.stat().st_size // 4096)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("mount") is None, reason="mounting a tmpfs needs root")
def test_a_disk_that_fills_at_the_completion_plot_keeps_the_record_in_place_and_names_the_file(blocks, tmp_path,
                                                                                              capsys):
    sized = tmp_path / "sized"
    assert main(["run", str(STACK), "--out", str(sized)]) == 0
    needed = sum(_pages(sized / name) for name in ("events.jsonl", "plan.json", "summary.json"))
    assert _pages(sized / "completion.png") > 3
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, needed + 2)  # the lock's page and one to spare: not the plot's
    try:
        capsys.readouterr()
        assert main(["run", str(STACK), "--out", str(disk / "run")]) == 3
        err = capsys.readouterr().err
        assert f"cannot write {disk / 'run' / 'completion.png'}: No space left on device" in err
        assert "the summary: complete" in err and "Traceback" not in err
        assert _entries(disk) == ["run"]  # in place, nothing stranded
        assert _entries(disk / "run") == ["events.jsonl", "plan.json", "summary.json"]
        assert _summary(disk / "run")["status"] == "complete"
    finally:
        subprocess.run(["umount", str(disk)], check=False)
