"""A peer planner for comparison: Fast Downward on PDDL files, through its driver script.

The driver ships compiled in the ``up-fast-downward`` package (a dev dependency); it
runs in a fresh temporary directory (its translator writes ``output.sas`` there) and
its ``sas_plan`` comes back as ``Action`` values named as in the PDDL files (lower case).
A plan that is not found is a status; a missing driver or a planner error is an error.
"""

from __future__ import annotations

import importlib.util
import logging
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from joinery.errors import JoineryError

from .result import Action, PlanStatus

log = logging.getLogger(__name__)

_UNSOLVABLE = {10, 11, 12, 13}
"""Driver exit codes for 'no plan': proved unsolvable, or search space exhausted."""
_OUT_OF_TIME = {21, 23, 24}
_PEAK = re.compile(r"^(?:Translator peak memory|Peak memory): (\d+) KB", re.MULTILINE)
"""The translator's and the search's own peak-memory lines."""
_GRACE_S = 10.0
"""How long after its own time limit the driver is given before it is killed."""


@dataclass(frozen=True)
class PeerResult:
    """What the peer planner found, its wall-clock time (translation and search) and the
    larger of the translator's and the search's own peak memory in KiB (0: not reported)."""

    status: PlanStatus
    actions: tuple[Action, ...] = ()
    seconds: float = 0.0
    reason: str | None = None
    peak_kib: int = 0


def fast_downward_driver() -> Path | None:
    """``fast-downward.py`` of the installed up-fast-downward package, if it and its search binary exist."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    root = Path(next(iter(spec.submodule_search_locations))) / "downward"
    driver, search = root / "fast-downward.py", root / "builds" / "release" / "bin" / "downward"
    return driver if driver.is_file() and search.is_file() else None


def parse_plan(text: str) -> tuple[Action, ...]:
    """``sas_plan`` lines ``(name arg ...)`` as 1-based actions; ``;`` lines are comments."""
    actions: list[Action] = []
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith(";"):
            continue
        name, *args = line.strip("()").split()
        actions.append(Action(len(actions) + 1, name, tuple(args)))
    return tuple(actions)


def fast_downward(domain: Path, problem: Path, time_limit: float = 60.0, alias: str = "lama-first",
                  search: str | None = None) -> PeerResult:
    """Run Fast Downward on the two files; give up after ``time_limit`` seconds.

    ``alias`` names one of the driver's configurations; ``search`` (e.g. ``astar(blind())``,
    optimal) is a search configuration used instead.
    """
    driver = fast_downward_driver()
    if driver is None:
        raise JoineryError("Fast Downward is not installed: no up_fast_downward/downward/fast-downward.py "
                           "with a compiled search binary (pip install up-fast-downward)")
    with tempfile.TemporaryDirectory(prefix="joinery-fd-") as work:
        files = [str(Path(domain).resolve()), str(Path(problem).resolve())]
        command = [sys.executable, str(driver), "--overall-time-limit", f"{max(1, round(time_limit))}s",
                   "--plan-file", "sas_plan"]
        command += (files + ["--search", search]) if search else (["--alias", alias] + files)
        started = time.monotonic()
        try:
            run = subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=time_limit + _GRACE_S)
        except subprocess.TimeoutExpired:
            return PeerResult(PlanStatus.TIMEOUT, seconds=time.monotonic() - started,
                              reason="killed past the time limit")
        seconds = time.monotonic() - started
        peak = max((int(kib) for kib in _PEAK.findall(run.stdout)), default=0)
        plan = Path(work) / "sas_plan"
        if run.returncode == 0 and plan.is_file():
            actions = parse_plan(plan.read_text())
            log.info("fast downward %s: plan of %d steps in %.3f s", problem, len(actions), seconds)
            return PeerResult(PlanStatus.SOLVED, actions, seconds, peak_kib=peak)
    if run.returncode in _UNSOLVABLE:
        return PeerResult(PlanStatus.UNSATISFIABLE, seconds=seconds,
                          reason=f"no plan (driver exit code {run.returncode})", peak_kib=peak)
    if run.returncode in _OUT_OF_TIME:
        return PeerResult(PlanStatus.TIMEOUT, seconds=seconds,
                          reason=f"time limit reached (driver exit code {run.returncode})", peak_kib=peak)
    tail = "\n".join((run.stdout + run.stderr).strip().splitlines()[-15:])
    raise JoineryError(f"Fast Downward failed on {domain} and {problem} (exit code {run.returncode}):\n{tail}")
