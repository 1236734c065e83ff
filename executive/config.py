"""Task files: one YAML file read into a frozen ``TaskConfig`` for ``joinery run``.

The generic keys are the executive's; every other key belongs to the task's domain
(``domain``, default ``beams``), which reads and checks its own part (beams:
``assembly`` and ``beams``, the XML files). Every generic key has the default shown::

    domain: beams                  # the task domain (joinery domains lists them)
    planner:                       # joinery.planners.pipeline.PlanOptions
      layers: 3                    # 3 (abstract, coarse, fine) or 2 (REBA baseline)
      prune: true                  # location-pruning heuristic
      time_limit: 60.0             # seconds per planning call; null: no limit
    tree: <the domain's tree, else trees/assembly.yaml>   # behaviour-tree description
    seed: 0                        # seed (>= 0) of the world's and the faults' random numbers
    simulation:                    # joinery.skills.sim.settings.SimSettings; the domain's (Domain.simulation)
      gui: false                   #   unless a key here says otherwise (beams: these; Tool Tidy: 240 Hz)
      time_step: 0.004166666666666667     # simulated seconds per physics step (1/240)
      control_rate: 120.0          # skill control periods per simulated second (Hz)
      gif: true                    # record a GIF from the fixed camera (rendered in a process of its own)
      frame_every: 0.5             # simulated seconds between GIF frames
      frame_width: 480             # GIF frame size (pixels)
      frame_height: 360
      sim_time_limit: 1800.0       # simulated seconds before the run is stopped
    faults: {}                     # skill name: probability (0..1) that an action of it fails
    max_replans: 10
    output: runs/<task name>       # run record directory

Relative paths in a task file are relative to the file; the default ``output`` is
relative to the working directory. Every problem of a file (unknown key, wrong type,
missing file, probability outside 0..1, YAML syntax, unknown domain) is reported at
once in one ``ConfigError`` that names the file and the key.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Annotated, Any

from annotated_types import Ge, Interval

from joinery import trees
from joinery.domains.api import Task, TaskSettings
from joinery.domains.registry import DEFAULT, DomainRegistry
from joinery.errors import ConfigError
from joinery.planners.pipeline import PlanOptions
from joinery.settings import kind, parse, read_yaml, shown
from joinery.skills.sim.settings import SimSettings

TASK_PLANNER = PlanOptions(time_limit=60.0)
"""The planner settings of a task file that has no ``planner`` section."""


def _default_tree() -> Path:
    return Path(trees.__file__).parent / "assembly.yaml"


Probability = Annotated[float, Interval(ge=0.0, le=1.0)]


@dataclass(frozen=True)
class _Generic:
    """The executive's keys of a task file, as written (paths still relative)."""

    domain: str = DEFAULT
    planner: PlanOptions = TASK_PLANNER
    tree: str | None = None
    seed: Annotated[int, Ge(0)] = 0
    simulation: SimSettings = SimSettings()
    faults: dict[str, Probability] = field(default_factory=dict)
    max_replans: Annotated[int, Ge(0)] = 10
    output: str | None = None


GENERIC_KEYS = tuple(_Generic.__dataclass_fields__)


@dataclass(frozen=True)
class TaskConfig:
    """One run: which domain's task, how to plan and execute it, where to write the record.

    ``path`` is the task file (None for a task given on the command line); ``task``
    is the domain's part of it; ``faults`` maps a skill name to the probability that
    an action of that skill fails.
    """

    path: Path | None
    domain: str
    task: TaskSettings
    output: Path
    planner: PlanOptions = _Generic.planner
    tree: Path = field(default_factory=_default_tree)
    seed: int = _Generic.seed
    simulation: SimSettings = _Generic.simulation
    faults: Mapping[str, float] = field(default_factory=dict)
    max_replans: int = _Generic.max_replans

    @property
    def name(self) -> str:
        """The task's name: the task file's stem, else the domain task's."""
        return self.path.stem if self.path is not None else self.task.name

    def load(self, domains: DomainRegistry | None = None) -> Task:
        """The domain's task (the domain is looked up among the installed ones by default)."""
        return (domains or DomainRegistry.discover()).get(self.domain).load(self.task)

    def with_overrides(self, overrides: Overrides | None) -> TaskConfig:
        """This task with the command line's settings applied (faults are merged per skill)."""
        if overrides is None:
            return self
        problems = [f"--faults {skill}={p}: probability must be between 0 and 1"
                    for skill, p in (overrides.faults or {}).items() if not 0.0 <= p <= 1.0]
        if overrides.seed is not None and overrides.seed < 0:
            problems.append(f"--seed {overrides.seed}: must be at least 0")
        if problems:
            raise ConfigError("command line", problems)
        config = self
        if overrides.out is not None:
            config = replace(config, output=Path(overrides.out))
        if overrides.seed is not None:
            config = replace(config, seed=overrides.seed)
        if overrides.gui is not None:
            config = replace(config, simulation=replace(config.simulation, gui=overrides.gui))
        if overrides.faults:
            config = replace(config, faults={**config.faults, **overrides.faults})
        return config

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready copy (paths as strings), e.g. for the run record."""
        return {"path": str(self.path) if self.path else None, "domain": self.domain, "task": self.task.as_dict(),
                "output": str(self.output), "planner": vars(self.planner), "tree": str(self.tree), "seed": self.seed,
                "simulation": vars(self.simulation), "faults": dict(self.faults), "max_replans": self.max_replans}


@dataclass(frozen=True)
class Overrides:
    """Settings from the command line that replace the task file's; None keeps the file's."""

    out: Path | None = None
    seed: int | None = None
    gui: bool | None = None
    faults: Mapping[str, float] | None = None


def parse_faults(items: Sequence[str]) -> dict[str, float]:
    """``["pick=0.2", "insert=0.1"]`` → ``{"pick": 0.2, "insert": 0.1}``; raise ``ConfigError``."""
    faults: dict[str, float] = {}
    problems = []
    for item in items:
        skill, sep, value = item.partition("=")
        try:
            probability = float(value)
        except ValueError:
            probability = float("nan")
        if not sep or not skill.strip() or probability != probability:
            problems.append(f"--faults {item!r}: expected SKILL=P with P a number between 0 and 1")
        elif not 0.0 <= probability <= 1.0:
            problems.append(f"--faults {item}: probability must be between 0 and 1")
        else:
            faults[skill.strip()] = probability
    if problems:
        raise ConfigError("command line", problems)
    return faults


def task_for(domain: str, section: Mapping[str, Any], base: Path, source: str = "command line",
             domains: DomainRegistry | None = None) -> TaskConfig:
    """A task of ``domain`` from its own keys alone (e.g. ``joinery run ASSEMBLY.xml --beams B.xml``)."""
    definition = _domain(domain, domains or DomainRegistry.discover(), source)
    settings = definition.read(section, base, source)
    return TaskConfig(path=None, domain=domain, task=settings, output=default_output(settings.name),
                      tree=definition.tree or _default_tree())


def default_output(name: str) -> Path:
    """Where a run's record goes unless told: ``runs/<name>`` (relative to the working directory)."""
    return Path("runs") / name


def load_task(path: Path, overrides: Overrides | None = None, domains: DomainRegistry | None = None) -> TaskConfig:
    """Read a task file; raise ``ConfigError`` listing every problem in it."""
    path = Path(path)
    source = str(path)
    data = read_yaml(path)
    if data is None:
        raise ConfigError(source, ["empty task file: expected a mapping of keys (see joinery.executive.config)"])
    if not isinstance(data, dict):
        raise ConfigError(source, [f"expected a mapping of keys at the top level, found {kind(data)}"])
    name = data.get("domain", DEFAULT)
    if not isinstance(name, str):
        raise ConfigError(source, [f"key domain: expected a domain name (a string), "
                                   f"found {kind(name)} ({shown(name)})"])
    definition = _domain(name, domains or DomainRegistry.discover(), source)
    problems = _unknown_keys(data, (*GENERIC_KEYS, *definition.keys))
    written = {k: v for k, v in data.items()
               if k in GENERIC_KEYS and not (k in ("planner", "simulation") and v is None)}
    if isinstance(written.get("planner"), dict):  # a planner section keeps the task time limit unless it sets one
        written["planner"] = {"time_limit": TASK_PLANNER.time_limit, **written["planner"]}
    simulation = definition.simulation
    if isinstance(written.get("simulation"), dict):  # a simulation section overrides the domain's settings
        written["simulation"] = {**asdict(simulation), **written["simulation"]}
    else:
        written.setdefault("simulation", asdict(simulation))
    generic: _Generic | None = None
    settings: TaskSettings | None = None
    try:
        generic = parse(_Generic, written, source)
    except ConfigError as exc:
        problems += exc.problems
    try:
        settings = definition.read({k: v for k, v in data.items() if k in definition.keys}, path.parent, source)
    except ConfigError as exc:
        problems += exc.problems
    tree = definition.tree or _default_tree()
    if generic is not None and generic.tree is not None:
        tree = _resolve(generic.tree, path.parent)
        if not tree.is_file():
            problems.append(f"key tree: {'is not a file' if tree.exists() else 'file not found'}: {tree}")
    if problems or generic is None or settings is None:
        raise ConfigError(source, problems)
    output = _resolve(generic.output, path.parent) if generic.output else default_output(settings.name)
    config = TaskConfig(path=path, domain=name, task=settings, output=output, planner=generic.planner, tree=tree,
                        seed=generic.seed, simulation=generic.simulation, faults=generic.faults,
                        max_replans=generic.max_replans)
    return config.with_overrides(overrides)


def _domain(name: str, domains: DomainRegistry, source: str) -> Any:
    if name in domains.entries:
        return domains.get(name)
    known = ", ".join(sorted(domains.entries)) or "none"
    why = f"; plugins that failed to load: {'; '.join(domains.load_errors)}" if domains.load_errors else ""
    raise ConfigError(source, [f"key domain: unknown domain {name!r} (installed: {known}{why})"])


def _unknown_keys(data: Mapping[Any, Any], known: Sequence[str]) -> list[str]:
    problems = []
    for key in data:
        if key in known:
            continue
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]}?" if close else f"known keys: {', '.join(known)}"
        problems.append(f"unknown key {key} ({hint})")
    return problems


def _resolve(value: str, base: Path) -> Path:
    path = Path(value).expanduser()
    return path if path.is_absolute() else (base / path).resolve()
