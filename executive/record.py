"""The run record: what happened during one run, written as it happens.

A run's directory holds

- ``events.jsonl``: one JSON object per line, ``{"t_sim", "t_wall", "kind", ...payload}``,
  flushed after every line so that a crashed run leaves a readable record;
- ``plan.json``: the plan executed (the latest after replanning);
- ``summary.json``: the ``Summary`` of the run, written once at its end (absent after a crash);
- ``run.gif`` and ``completion.png`` (``executive.report``), written at the end.

While the run goes, these are written into a fresh sibling directory
(``.<name>.running-<pid>``), moved into place when the run ends: an earlier record in the
same place is replaced only then, and never by a run that fails to start or is killed.
A file that cannot be written (a full disk) does not stop the run: the record notes it
(``unwritten``), keeps what was written and is moved into place all the same; the caller
reports it.

``t_sim`` is simulated seconds since the world was built, ``t_wall`` wall-clock seconds
since the record was opened.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import logging
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any, TextIO

from joinery.errors import ConfigError

from .output import fresh_directory, move_into_place, record_problems, replace_text, resolved
from .signals import deferred

log = logging.getLogger(__name__)

EVENTS, PLAN, SUMMARY = "events.jsonl", "plan.json", "summary.json"


class EventKind(enum.StrEnum):
    """What an event line records."""

    ACTION_START = "action_start"
    """A skill starts a fine action (payload: the action and its step)."""
    ACTION_END = "action_end"
    """A fine action ended (payload: success as judged geometrically, the skill's message and data)."""
    OBSERVATION = "observation"
    """The world was observed after an action (payload: mismatches against the plan)."""
    REPLAN = "replan"
    """Planning starts again from the observed state (payload: why)."""
    ROUND = "round"
    """A plan was carried out short of the goal; the next round plans with what was observed (payload: why)."""
    PLAN = "plan"
    """A plan was made (payload: status, lengths, seconds)."""
    ERROR = "error"
    """Something went wrong that ends or spoils the run (payload: message)."""
    FAULT = "fault"
    """A fault was injected into an action (payload: skill, probability)."""
    STATUS = "status"
    """Progress of the run as a whole (payload: completion, what starts or ends)."""
    GIF = "gif"
    """The run's GIF was written (payload: frames, seconds the render process spent on them)."""


class RunStatus(enum.StrEnum):
    """How a run ended."""

    COMPLETE = "complete"
    """The task's goal is reached (beams: every beam placed, every connection fastened)."""
    INCOMPLETE = "incomplete"
    """The run stopped (replan or time limit, no plan) short of the goal."""
    ERROR = "error"
    """The run could not go on: the world, a skill or the planner failed."""


@dataclass(frozen=True)
class Summary:
    """The outcome of one run: the executive's figures and the task domain's own counts.

    ``completion`` is the domain's progress measure (0..1); ``counts`` are the domain's
    summary figures (beams: connections fastened and total, beams placed and total);
    times are seconds.
    """

    status: str
    """A ``RunStatus`` (a plain string is converted on construction)."""
    completion: float
    actions_executed: int
    replans: int
    """Planning attempts after the first (at most the task's ``max_replans``)."""
    counts: Mapping[str, int] = field(default_factory=dict)
    plans_failed: int = 0
    """Planning attempts that found no plan (unsatisfiable, timeout, the planner raised)."""
    failures: Mapping[str, int] = field(default_factory=dict)
    """Failed actions per skill name, those that an injected fault spoiled included."""
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    seed: int = 0
    reason: str = ""
    """Why the run stopped: the goal reached, the replan budget spent, a time limit, interrupted..."""
    audit: Mapping[str, Any] = field(default_factory=dict)
    """The simulation's ground truth beside the observer's figures (``Episode.audit``; empty: none)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "status", RunStatus(self.status))

    def as_dict(self) -> dict[str, Any]:
        """Status and completion first, then the domain's counts, then the executive's figures."""
        return {
            "status": str(self.status),
            "completion": self.completion,
            **dict(self.counts),
            "actions_executed": self.actions_executed,
            "replans": self.replans,
            "plans_failed": self.plans_failed,
            "failures": dict(sorted(self.failures.items())),
            "sim_seconds": self.sim_seconds,
            "wall_seconds": self.wall_seconds,
            "seed": self.seed,
            "reason": self.reason,
            **({"audit": dict(self.audit)} if self.audit else {}),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Summary:
        """Read back ``as_dict()``: the keys that are no field are the domain's counts."""
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names},
                   counts={k: v for k, v in data.items() if k not in names})


def _jsonable(value: object) -> Any:
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        as_dict = getattr(value, "as_dict", None)
        return as_dict() if callable(as_dict) else dataclasses.asdict(value)
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=str)
    tolist = getattr(value, "tolist", None)  # numpy arrays and scalars
    if callable(tolist):
        return tolist()
    return str(value)


def _dump(data: object, **kwargs: Any) -> str:
    return json.dumps(data, default=_jsonable, **kwargs)


def check_output(out_dir: Path, source: str = "command line") -> None:
    """Refuse a record directory that would overwrite something that is no run record
    (``ConfigError`` naming it; see ``executive.output``)."""
    problems = record_problems(f"output {out_dir}", Path(out_dir), EVENTS, "run record")
    if problems:
        raise ConfigError(source, problems)


class RunRecord:
    """Writes one run's directory; ``sim_clock`` returns the simulated time for each event.

    Nothing of an earlier record is touched while the run goes: the record is written,
    as it happens, into a fresh sibling directory (``.<name>.running-<pid>``), and
    ``close()`` moves it into place, replacing the earlier record. A run that is killed
    leaves its fresh directory (readable) and the earlier record as they were.
    """

    def __init__(self, out_dir: Path, sim_clock: Callable[[], float] | None = None) -> None:
        self.out_dir = resolved(out_dir)
        check_output(self.out_dir)
        self.work_dir = fresh_directory(self.out_dir, "running")
        self.sim_clock = sim_clock
        self._started = time.monotonic()
        self._events: TextIO | None = open(self.work_dir / EVENTS, "w", encoding="utf-8")  # noqa: SIM115 (closed in close())
        self.count = 0
        self.unwritten: dict[str, str] = {}
        """Files of the record that could not be written (or not whole), and why."""

    def path(self, name: str) -> Path:
        """Where the record's file ``name`` is: the fresh directory while open, then its place."""
        return (self.work_dir if self._open else self.out_dir) / name

    @property
    def _open(self) -> bool:
        return getattr(self, "_events", None) is not None

    @property
    def events_path(self) -> Path:
        return self.path(EVENTS)

    @property
    def plan_path(self) -> Path:
        return self.path(PLAN)

    @property
    def summary_path(self) -> Path:
        return self.path(SUMMARY)

    def event(self, kind: str, **fields: Any) -> dict[str, Any]:
        """Append one event line and flush it; ``t_sim`` in ``fields`` overrides the clock.

        Returns the event as written. ``kind`` must be an ``EventKind`` value.
        """
        if self._events is None:
            raise ValueError(f"run record {self.out_dir} is closed")
        kind = EventKind(kind)
        t_sim = fields.pop("t_sim", None)
        if t_sim is None:
            t_sim = self.sim_clock() if self.sim_clock is not None else 0.0
        event: dict[str, Any] = {"t_sim": float(t_sim), "t_wall": time.monotonic() - self._started, "kind": kind.value}
        if "t_wall" in fields:
            raise ValueError("t_wall is set by the run record, not by the caller")
        event.update(fields)
        if EVENTS not in self.unwritten:
            try:
                self._events.write(_dump(event) + "\n")
                self._events.flush()
            except OSError as error:  # the events so far stay; the run goes on without more
                self.note_unwritten(EVENTS, error)
        self.count += 1
        return event

    def write_plan(self, plan: Mapping[str, Any]) -> Path:
        """Write (or replace) ``plan.json``."""
        return self._write(self.plan_path, plan)

    def write_summary(self, summary: Summary | Mapping[str, Any]) -> Path:
        """Write ``summary.json``."""
        return self._write(self.summary_path, summary.as_dict() if isinstance(summary, Summary) else summary)

    def _write(self, path: Path, data: object) -> Path:
        return self.write_file(path.name, lambda target: replace_text(target, _dump(data, indent=2) + "\n"))

    def write_file(self, name: str, write: Callable[[Path], object]) -> Path:
        """Let ``write`` make the record's file ``name`` (a picture, say); one that fails for want of
        disk or permission is noted in ``unwritten`` and leaves no part of itself."""
        path = self.path(name)
        try:
            write(path)
        except OSError as error:
            path.unlink(missing_ok=True)
            self.note_unwritten(name, error)
        else:
            self.unwritten.pop(name, None)
            log.debug("wrote %s", path)
        return path

    def note_unwritten(self, name: str, why: OSError | str) -> None:
        """Note that the record's file ``name`` could not be written (or not whole)."""
        text = why if isinstance(why, str) else (why.strerror or str(why))
        self.unwritten.setdefault(name, text)
        log.info("cannot write %s: %s", self.path(name), text)  # the caller names every such file

    def problems(self) -> list[str]:
        """The files that could not be written, each with its place and why."""
        return [f"cannot write {self.path(name)}: {why}" for name, why in self.unwritten.items()]

    def close(self) -> None:
        """Close the events file and move the record into place (replacing an earlier one)."""
        if self._events is None:
            return
        try:
            self._events.close()
        except OSError as error:
            self.note_unwritten(EVENTS, error)
        self._events = None
        check_output(self.out_dir)  # still a record (or empty): replace it
        with deferred():
            move_into_place(self.work_dir, self.out_dir)
        log.info("%s: %d events", self.events_path, self.count)

    def __enter__(self) -> RunRecord:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def read_events(path: Path) -> Iterator[dict[str, Any]]:
    """The events of an ``events.jsonl`` file in order (a cut-off last line is skipped)."""
    with open(path, encoding="utf-8") as lines:
        for line in lines:
            try:
                yield json.loads(line)
            except json.JSONDecodeError:
                if line.endswith("\n"):
                    raise
                log.warning("%s: last line is cut off", path)
