"""What a task domain hands the executive: the protocols of a domain plugin.

A domain plugin (entry-point group ``joinery.domains``, see ``domains.registry.DomainHooks``)
registers one ``Domain`` per task family. The executive knows nothing else of a
task: it reads the generic keys of a task file itself and hands the rest to the
domain (``Domain.read``), loads the static ``Task`` (``Domain.load``: its planning
problems and the names of the skills its fine plans need) and starts one ``Episode``
per run (``Task.start``), which owns the run's world, skill context and observer.

Frames and units are the domain's own; the executive only steps the world,
captures frames of it and compares fluents.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from joinery.planners.domain import TaskDomain
    from joinery.planners.pipeline import Start
    from joinery.planners.result import Action, State
    from joinery.skills.api import SkillCall
    from joinery.skills.sim.settings import SimSettings


class World(Protocol):
    """A simulated cell as the executive drives it (one control period per ``step``)."""

    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        ...

    @property
    def steps(self) -> int:
        """Control periods stepped since the world was built."""
        ...

    def step(self) -> None:
        """Advance one control period."""

    def capture(self, width: int, height: int) -> np.ndarray:
        """An RGB picture (height x width x 3, uint8) of the cell for the run's GIF."""
        ...

    def close(self) -> None:
        """Free the physics client."""


@runtime_checkable
class Posable(Protocol):
    """A world whose pictures a copy of it can take in another process (built from the same
    task and seed): ``snapshot`` says where every body is, ``show`` poses the copy so."""

    def snapshot(self) -> Sequence[object]:
        """Where every body is now (picklable, small)."""
        ...

    def show(self, states: Sequence[object]) -> None:
        """Pose the bodies as ``states`` has them, kinematically."""


@dataclass(frozen=True)
class Progress:
    """How far a task is, read from an observed state.

    ``completion`` is 0..1 (what the completion plot shows); ``complete`` is the goal
    reached; ``counts`` are the domain's own summary figures (e.g. beams placed).
    """

    completion: float
    complete: bool
    counts: Mapping[str, int] = field(default_factory=dict)


class TaskSettings(Protocol):
    """A domain's part of a task file, read and checked (frozen)."""

    @property
    def name(self) -> str:
        """The run's name: the default record directory is ``runs/<name>``."""
        ...

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready copy for the run record."""
        ...


class Task(Protocol):
    """One loaded task of a domain, static: its name, skills and planning problems."""

    @property
    def name(self) -> str: ...

    @property
    def planning(self) -> TaskDomain:
        """The abstract, coarse and fine problems for ``planners``, as known before any run."""
        ...

    @property
    def skills(self) -> frozenset[str]:
        """Names of the skills the task's fine actions need."""
        ...

    def start(self, simulation: SimSettings, seed: int) -> Episode:
        """A run of the task in a fresh simulated cell for ``seed`` (the same seed repeats exactly)."""
        ...


class Episode(Protocol):
    """One run of a task: it owns the run's world, what its skills run with, and its observer or
    belief. ``domains.episode.EpisodeBase`` gives the defaults of every member but ``skill_context``,
    ``observe`` and ``progress``."""

    @property
    def world(self) -> World: ...

    @property
    def skill_context(self) -> object:
        """What the domain's skills run with."""
        ...

    @property
    def planning(self) -> TaskDomain:
        """The layer problems as the task is known now (a belief may have grown since the start)."""
        ...

    def observe(self) -> Start:
        """The world in the planner's vocabulary: the fine state and its coarse projection."""
        ...

    def mismatches(self, expected: State, observed: State) -> list[str]:
        """Why the world is off plan after an action (empty: it is on plan)."""
        ...

    def needless(self, action: Action) -> str | None:
        """Why a planned action may be skipped as the world is now (None: run it); called before
        every action, so it observes the world only for the actions it may skip."""
        ...

    def progress(self, state: State) -> Progress:
        """Completion and summary counts of an observed fine state."""
        ...

    def describe(self, state: State) -> dict[str, Any]:
        """What the run record's observation events show of a fine state (JSON-ready)."""
        ...

    def inject_fault(self, call: SkillCall, rng: np.random.Generator) -> str | None:
        """Perturb the world after ``call`` succeeded, as a fault of it; what was done (None: nothing)."""
        ...

    def audit(self) -> dict[str, Any]:
        """What the simulation knows beyond the observer, at the end of a run (JSON-ready ground
        truth for benchmarks and for checking the observer; empty when the observer reads the truth).

        ``truth_complete`` (a bool), where given, is whether the goal is reached in truth: a run
        that believes its goal reached is not ``complete`` when it is False, and its reason gives
        ``contradicts`` (a list of texts: what the belief claims that the truth does not show)."""
        ...

    def close(self) -> None:
        """Free the world."""


DOMAIN_MEMBERS = ("name", "keys", "tree", "simulation", "read", "load")
"""What a registered ``Domain`` must have (``missing``)."""
TASK_MEMBERS = ("name", "planning", "skills", "start")
"""What a loaded ``Task`` must have (``missing``)."""
EPISODE_MEMBERS = ("world", "skill_context", "planning", "observe", "mismatches", "needless", "progress", "describe",
                   "inject_fault", "audit", "close")
"""What a started ``Episode`` must have."""


def missing(item: object, members: Sequence[str]) -> list[str]:
    """The members ``item`` lacks, looked up without calling them (a property is not evaluated)."""
    absent = object()
    return [m for m in members if inspect.getattr_static(item, m, absent) is absent]


class Domain(Protocol):
    """A task family: reads its part of task files and loads tasks.

    ``keys`` are the top-level task-file keys the domain reads (beside the generic
    ones: ``domain``, ``planner``, ``tree``, ``seed``, ``simulation``, ``faults``,
    ``max_replans``, ``output``). ``tree`` is the behaviour tree its task files run
    unless they name one (None: the executive's ``trees/assembly.yaml``);
    ``simulation`` the simulation settings they start from (a task file's
    ``simulation`` section overrides them key by key). A domain may also give ``nodes``:
    behaviour-tree node types of its own for its tree files (``domains.nodes.TreeNodes``).
    """

    name: str
    keys: tuple[str, ...]
    tree: Path | None
    simulation: SimSettings

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> TaskSettings:
        """Check the domain's keys of the task file ``source`` (relative paths from ``base``).

        Raises ``ConfigError`` naming ``source`` and every bad key; does no expensive work.
        """
        ...

    def load(self, settings: TaskSettings) -> Task:
        """The task the settings describe (``InputError`` for bad task input)."""
        ...


@runtime_checkable
class PddlExport(Protocol):
    """A domain task that can write its coarse problem as PDDL (for outside planners)."""

    def write_pddl(self, directory: Path) -> list[Path]:
        """Write the domain and problem files into ``directory``; return their paths."""
        ...


@runtime_checkable
class Preparable(Protocol):
    """A domain task whose runs need something made once and kept (trained models, say): a run
    prepares it before its tree starts (a tick must never block on it), a sweep before its
    workers start, so that parallel runs do not each make it."""

    def prepare(self, progress: Callable[[str], None]) -> None:
        """Make (or load) what every run of the task needs; idempotent. Each stage that makes
        something long says so to ``progress`` (a line: what it makes and roughly how long)."""
        ...
