"""Functions the Ray tests run in workers (importable there: a local Ray's workers share the driver's path)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from joinery.executive.config import TaskConfig
from joinery.executive.episode import EpisodeOutcome


def square(x: int) -> int:
    return x * x


def refuse_two(x: int) -> int:
    if x == 2:
        raise ValueError("two is refused")
    return x


def crash_once(marker: str, x: int) -> int:
    """Kill the worker process the first time (``marker`` not there yet), return ``x`` after."""
    if not Path(marker).exists():
        Path(marker).touch()
        os._exit(1)
    return x


def scripted_episode(config: TaskConfig, seed: int, out: Path) -> EpisodeOutcome:
    """An episode of the sweep's unit tests: seed 1 raises, seed 2 kills its worker on its first
    try, the others come back complete (seed 3 incomplete) at once, without a simulation, their
    record ``out/summary.json`` written."""
    if seed == 1:
        raise RuntimeError("seed 1: the node lost its disk")
    if seed == 2:
        crash_once(str(out.parent / "crashed_once"), seed)
    status = "incomplete" if seed == 3 else "complete"
    summary = {"status": status, "completion": 1.0 if status == "complete" else 0.5, "actions_executed": 10,
               "replans": seed, "plans_failed": 0, "failures": {"fasten": seed}, "sim_seconds": 100.0 + seed,
               "wall_seconds": 10.0 + seed, "seed": seed, "reason": "scripted"}
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary))
    return EpisodeOutcome(seed=seed, summary=summary, host="test", pid=os.getpid(), seconds=0.01, max_rss_mb=1.0)


def wait_for_stop(directory: str, seconds: float) -> str:
    """Write ``directory/started``, sleep ``seconds``; stopped (a ``KeyboardInterrupt``), write
    ``directory/stopped`` first, as an episode finishes its record."""
    Path(directory, "started").touch()
    try:
        for _ in range(round(seconds * 10)):  # short sleeps: Ray's cancel interrupts between them
            time.sleep(0.1)
    except KeyboardInterrupt:
        Path(directory, "stopped").touch()
        raise
    return "slept"


def environment(name: str) -> str | None:
    """The worker's ``$name``."""
    return os.environ.get(name)
