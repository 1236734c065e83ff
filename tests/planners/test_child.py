"""Searches in a child process: errors and deaths come back named, and no child outlives its
parent, killed by a real signal. The waits only guard against a hang."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from joinery.errors import JoineryError, ProgramError
from joinery.planners import child, solver
from joinery.planners.problem import Problem
from joinery.planners.result import PlanStatus
from tests.planners.test_cancel import HANG_GUARD_S, PIGEONHOLE, cancelled_after


def gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (a zombie waiting for its reaper has ended too)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def wait_gone(pid: int) -> bool:
    ends = time.monotonic() + HANG_GUARD_S
    while time.monotonic() < ends:
        if gone(pid):
            return True
        time.sleep(0.05)
    return False


def test_an_error_in_the_child_is_raised_naming_the_program(tmp_path):
    broken = tmp_path / "broken.lp"
    broken.write_text("#program base.\np(X) :- q.\n")  # X is unsafe: grounding fails
    problem = Problem("broken", (broken,), (), frozenset(), (), 0, 0)
    with pytest.raises(ProgramError, match="broken.lp"):
        solver.plan(problem, time.monotonic() + 60)


def test_a_child_killed_from_outside_is_an_error_naming_the_signal():
    answers: list[object] = []

    def search() -> None:
        try:
            answers.append(solver.plan(PIGEONHOLE, time.monotonic() + 1e6))
        except JoineryError as exc:
            answers.append(exc)

    worker = threading.Thread(target=search, daemon=True)
    worker.start()
    time.sleep(1.0)  # the child is solving now
    busy = [pid for pid in _children() if pid not in child.pids()]
    assert len(busy) == 1
    os.kill(busy[0], signal.SIGKILL)
    worker.join(HANG_GUARD_S)
    assert not worker.is_alive()
    assert isinstance(answers[0], JoineryError) and "killed by signal 9" in str(answers[0]), answers


def _children() -> list[int]:
    """This process's child processes that serve searches."""
    found = []
    for task in Path(f"/proc/{os.getpid()}/task").iterdir():
        for pid in (task / "children").read_text().split():
            if "joinery.planners.child" in Path(f"/proc/{pid}/cmdline").read_text():
                found.append(int(pid))
    return found


def test_cancel_kills_the_child_and_a_new_one_serves_the_next_search():
    outcome = cancelled_after(0.5, lambda cancel: solver.plan(PIGEONHOLE, cancel=cancel))
    assert outcome.status is PlanStatus.CANCELLED
    assert all(pid in child.pids() for pid in _children())  # the cancelled one is gone, none is busy
    assert solver.plan(PIGEONHOLE, time.monotonic() + 0.3).status is PlanStatus.TIMEOUT


PARENT = textwrap.dedent("""
    import sys, threading, time
    from pathlib import Path
    from joinery.planners import child, solver
    from joinery.planners.problem import Problem

    quick = Problem("quick", (Path(sys.argv[1]),), (), frozenset(), (), 0, 0)
    hard = Problem("hard", (Path(sys.argv[2]),), (), frozenset(), (), 0, 0)
    # a child started by a thread that then ends (as the executive plans) must live on
    starter = threading.Thread(target=lambda: solver.plan(quick, time.monotonic() + 60))
    starter.start()
    starter.join()
    time.sleep(0.5)
    print(*child.pids(), flush=True)
    solver.plan(hard, time.monotonic() + 1e6)  # busy until killed
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the processes are read from /proc")
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_no_child_outlives_its_parent(tmp_path, how):
    quick = tmp_path / "quick.lp"
    quick.write_text("#program base.\n")
    parent = subprocess.Popen([sys.executable, "-c", PARENT, str(quick), str(PIGEONHOLE.programs[0])],
                              stdout=subprocess.PIPE, text=True)
    assert parent.stdout is not None
    pids = [int(p) for p in parent.stdout.readline().split()]
    assert len(pids) == 1, "the child of the thread that ended is alive and idle"
    time.sleep(0.5)  # it is solving the hard problem now
    assert not gone(pids[0])
    parent.send_signal(how)
    parent.wait(HANG_GUARD_S)
    assert wait_gone(pids[0]), f"the solver process {pids[0]} outlived its parent"
