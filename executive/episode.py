"""One seeded episode of a sweep, as a worker runs it: a task run whose outcome comes back small.

What is sent to the worker is the ``TaskConfig`` (a few hundred bytes: the task's settings
and file paths, which the worker reads itself), the seed and the record directory; what
comes back is an ``EpisodeOutcome``: the run's ``Summary`` as a dict, or the error and
traceback of an episode that raised, and where and how it ran. Never a world.
"""

from __future__ import annotations

import os
import platform
import resource
import time
import traceback
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from .config import TaskConfig
from .record import RunStatus

SUMMARY_FIGURES: dict[str, tuple[type, ...]] = {"status": (str,), "completion": (int, float), "replans": (int,),
                                                "failures": (dict,), "sim_seconds": (int, float),
                                                "wall_seconds": (int, float)}
"""The keys of a run's summary that a sweep's figures read, and their types."""


@dataclass(frozen=True)
class EpisodeOutcome:
    """How one episode ended. ``summary`` is ``Summary.as_dict()`` (None when it raised)."""

    seed: int
    summary: dict[str, Any] | None = None
    error: str | None = None
    traceback: str | None = None
    host: str = ""
    pid: int = 0
    seconds: float = 0.0
    """Wall seconds of the whole episode in the worker: loading the task and building the world too."""
    max_rss_mb: float = 0.0
    """Peak resident memory of the worker process so far (MiB)."""

    def __post_init__(self) -> None:
        if self.summary is None:
            if self.error is None:
                raise ValueError("an outcome holds the run's summary or the episode's error, found neither")
            return
        wrong = [key for key, types in SUMMARY_FIGURES.items()
                 if not isinstance(self.summary.get(key), types) or isinstance(self.summary.get(key), bool)]
        if wrong:
            raise ValueError(f"the summary lacks {', '.join(wrong)} (or holds a value of another type)")
        if self.summary["status"] not in set(RunStatus):
            raise ValueError(f"the summary's status {self.summary['status'][:40]!r} is none of "
                             f"{', '.join(RunStatus)}")

    @property
    def status(self) -> str:
        """The run's status (complete, incomplete, error), or ``failed`` when the episode raised."""
        return "failed" if self.summary is None else str(self.summary["status"])

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EpisodeOutcome:
        return cls(**data)


def run_episode(config: TaskConfig, seed: int, out: Path) -> EpisodeOutcome:
    """Run ``config``'s task with ``seed``, its record in ``out``; an exception (but Ctrl-C) is an outcome."""
    from .run import run_task  # the simulation stack loads in the worker, not in the sweep's driver

    clock = time.monotonic()
    summary: dict[str, Any] | None = None
    error = trace = None
    try:
        summary = run_task(replace(config, seed=seed, output=Path(out))).as_dict()
    except Exception as exc:
        error, trace = f"{type(exc).__name__}: {exc}", traceback.format_exc()
    return EpisodeOutcome(seed=seed, summary=summary, error=error, traceback=trace, host=platform.node(),
                          pid=os.getpid(), seconds=round(time.monotonic() - clock, 3),
                          max_rss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1))
