"""Task files: one YAML file read into a frozen ``TaskConfig`` for ``joinery run``.

Only ``assembly`` and ``beams`` are required; every other key has the default shown::

    assembly: ../d1.xml            # assembly XML
    beams: ../ramp_beams.xml       # beam-set XML
    planner:
      layers: 3                    # 3 (abstract, coarse, fine) or 2 (REBA baseline)
      prune: true                  # location-pruning heuristic
      time_limit: 60.0             # seconds per planning call; null: no limit
    tree: <trees package>/assembly.yaml   # behaviour-tree description
    seed: 0                        # seed (>= 0) of the world's and the faults' random numbers
    simulation:
      gui: false                   # open the pybullet GUI
      time_step: 0.004166666666666667     # simulated seconds per physics step (1/240)
      control_rate: 240.0          # skill control periods per simulated second (Hz)
      gif: true                    # record a GIF from the fixed camera
      frame_every: 0.5             # simulated seconds between GIF frames
      sim_time_limit: 1800.0       # simulated seconds before the run is stopped
    faults: {}                     # skill name: probability (0..1) that an action of it fails
    max_replans: 10
    output: runs/<assembly stem>   # run record directory

Relative paths in a task file are relative to the file; the default ``output`` is
relative to the working directory. Every problem of a file (unknown key, wrong type,
missing file, probability outside 0..1, YAML syntax) is reported at once in one
``ConfigError`` that names the file and the key.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from joinery.errors import ConfigError

if TYPE_CHECKING:
    from joinery.planners.pipeline import PlanOptions


def _default_tree() -> Path:
    from joinery import trees

    return Path(trees.__file__).parent / "assembly.yaml"


@dataclass(frozen=True)
class PlannerConfig:
    """How to plan: ``layers`` 3 or 2, location pruning, ``time_limit`` in seconds (None: none)."""

    layers: int = 3
    prune: bool = True
    time_limit: float | None = 60.0

    def plan_options(self) -> PlanOptions:
        from joinery.planners.pipeline import PlanOptions

        return PlanOptions(layers=self.layers, prune=self.prune, time_limit=self.time_limit)


@dataclass(frozen=True)
class SimulationConfig:
    """The simulated world: times in simulated seconds, ``control_rate`` in Hz."""

    gui: bool = False
    time_step: float = 1 / 240
    control_rate: float = 240.0
    gif: bool = True
    frame_every: float = 0.5
    sim_time_limit: float = 1800.0

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control period (the loader checks that this is a whole number)."""
        return max(1, round(1 / (self.control_rate * self.time_step)))


@dataclass(frozen=True)
class TaskConfig:
    """One run: what to build, how to plan and execute it, where to write the record.

    ``path`` is the task file (None for a task built from an assembly by ``for_assembly``);
    ``faults`` maps a skill name to the probability that an action of that skill fails.
    """

    path: Path | None
    assembly: Path
    beams: Path
    output: Path
    planner: PlannerConfig = PlannerConfig()
    tree: Path = field(default_factory=_default_tree)
    seed: int = 0
    simulation: SimulationConfig = SimulationConfig()
    faults: Mapping[str, float] = field(default_factory=dict)
    max_replans: int = 10

    @classmethod
    def for_assembly(cls, assembly: Path, beams: Path) -> TaskConfig:
        """The defaults for ``joinery run ASSEMBLY.xml --beams BEAMSET.xml``."""
        return cls(path=None, assembly=Path(assembly), beams=Path(beams), output=default_output(Path(assembly)))

    @property
    def name(self) -> str:
        """The task's name: the task file's stem, else the assembly's."""
        return (self.path or self.assembly).stem

    def with_overrides(self, overrides: Overrides | None) -> TaskConfig:
        """This task with the command line's settings applied (faults are merged per skill)."""
        if overrides is None:
            return self
        problems = [f"--faults {skill}={p}: probability must be between 0 and 1"
                    for skill, p in _out_of_range(overrides.faults or {})]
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
        data = asdict(self)
        data["faults"] = dict(self.faults)
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in data.items()}


def default_output(assembly: Path) -> Path:
    """Where a run's record goes unless told: ``runs/<assembly stem>`` (relative to the working directory)."""
    return Path("runs") / assembly.stem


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
            probability = math.nan
        if not sep or not skill.strip() or math.isnan(probability):
            problems.append(f"--faults {item!r}: expected SKILL=P with P a number between 0 and 1")
        elif not 0.0 <= probability <= 1.0:
            problems.append(f"--faults {item}: probability must be between 0 and 1")
        else:
            faults[skill.strip()] = probability
    if problems:
        raise ConfigError("command line", problems)
    return faults


def load_task(path: Path, overrides: Overrides | None = None) -> TaskConfig:
    """Read a task file; raise ``ConfigError`` listing every problem in it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read file: {exc.strerror or exc}"]) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), [f"not UTF-8 text: {exc.reason} at byte {exc.start}"]) from exc
    loader = _TaskLoader(text)
    try:
        data = loader.get_single_data()
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), [_yaml_problem(exc)]) from exc
    finally:
        loader.dispose()
    if loader.duplicates:
        raise ConfigError(str(path), loader.duplicates)
    if data is None:
        raise ConfigError(str(path), ["empty task file: expected a mapping with at least assembly and beams"])
    if not isinstance(data, dict):
        raise ConfigError(str(path), [f"expected a mapping of keys at the top level, found {_kind(data)}"])
    reader = _Reader(path.parent)
    config = reader.task(path, data)
    if reader.problems:
        raise ConfigError(str(path), reader.problems)
    assert config is not None
    return config.with_overrides(overrides)


# -- reading ------------------------------------------------------------------------------

_Section = type[PlannerConfig | SimulationConfig]
_SECTIONS: dict[str, _Section] = {"planner": PlannerConfig, "simulation": SimulationConfig}
_POSITIVE: tuple[Callable[[Any], bool], str] = (lambda v: v > 0, "greater than 0")
_RULES: dict[str, tuple[type, Callable[[Any], bool] | None, str]] = {
    "planner.layers": (int, lambda v: v in (2, 3), "2 or 3"),
    "planner.prune": (bool, None, ""),
    "planner.time_limit": (float, *_POSITIVE),
    "simulation.gui": (bool, None, ""),
    "simulation.gif": (bool, None, ""),
    "simulation.time_step": (float, *_POSITIVE),
    "simulation.control_rate": (float, *_POSITIVE),
    "simulation.frame_every": (float, *_POSITIVE),
    "simulation.sim_time_limit": (float, *_POSITIVE),
}
"""Section key → (type, check, what the check wants)."""
_TOP_KEYS = ("assembly", "beams", "planner", "tree", "seed", "simulation", "faults", "max_replans", "output")


class _TaskLoader(yaml.SafeLoader):
    """pyyaml's safe loader that also reports a key given twice (safe_load keeps the last silently)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.duplicates: list[str] = []

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        self.flatten_mapping(node)
        first: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if not isinstance(key, Hashable):
                continue  # the base class reports it with its line
            if key in first:
                self.duplicates.append(f"line {line}: key {key} given twice (first on line {first[key]})")
            else:
                first[key] = line
        return super().construct_mapping(node, deep=deep)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    if mark is None:
        return f"YAML syntax error: {problem}"
    return f"line {mark.line + 1}, column {mark.column + 1}: YAML syntax error: {problem}"


def _kind(value: object) -> str:
    if value is None:
        return "null"
    for kind, name in ((bool, "a boolean"), (int, "an integer"), (float, "a number"), (str, "a string"),
                       (list, "a list"), (dict, "a mapping")):
        if isinstance(value, kind):
            return name
    return type(value).__name__


def _out_of_range(faults: Mapping[str, float]) -> list[tuple[str, float]]:
    return [(skill, p) for skill, p in faults.items() if not 0.0 <= p <= 1.0]


class _Reader:
    """Turns the parsed YAML into config objects, collecting every problem on the way."""

    def __init__(self, base: Path) -> None:
        self.base = base
        self.problems: list[str] = []

    def task(self, path: Path, data: dict[Any, Any]) -> TaskConfig | None:
        values = self.known(data, _TOP_KEYS, "")
        for required in ("assembly", "beams"):
            if required not in values:
                self.problems.append(f"key {required} is missing (the {required} XML file)")
        kwargs: dict[str, Any] = {}
        for key in ("assembly", "beams", "tree"):
            if key in values:
                kwargs[key] = self.file(key, values[key])
        output = self.path("output", values["output"]) if "output" in values else None
        for section, cls in _SECTIONS.items():
            if section in values:
                kwargs[section] = self.section(section, values[section], cls)
        if "seed" in values:
            kwargs["seed"] = self.typed("seed", values["seed"], int, lambda v: v >= 0, "at least 0")
        if "max_replans" in values:
            kwargs["max_replans"] = self.typed("max_replans", values["max_replans"], int, lambda v: v >= 0,
                                               "at least 0")
        if "faults" in values:
            kwargs["faults"] = self.faults(values["faults"])
        if self.problems:
            return None
        return TaskConfig(path=path, output=output or default_output(kwargs["assembly"]), **kwargs)

    def known(self, data: dict[Any, Any], keys: Sequence[str], prefix: str) -> dict[str, Any]:
        """The entries of ``data`` with known keys; report the others with the closest known key."""
        values = {}
        for key, value in data.items():
            if key in keys:
                values[key] = value
                continue
            close = difflib.get_close_matches(str(key), keys, n=1, cutoff=0.6)
            hint = f"did you mean {prefix}{close[0]}?" if close else f"known keys: {', '.join(keys)}"
            self.problems.append(f"unknown key {prefix}{key} ({hint})")
        return values

    def section(self, name: str, data: object, cls: _Section) -> Any:
        if data is None:
            return cls()
        if not isinstance(data, dict):
            self.problems.append(f"key {name}: expected a mapping, found {_kind(data)}")
            return cls()
        before = len(self.problems)
        values = self.known(data, tuple(f.name for f in fields(cls)), f"{name}.")
        kwargs = {key: self.section_value(f"{name}.{key}", value) for key, value in values.items()}
        if len(self.problems) > before:
            return cls()
        config = cls(**kwargs)
        if isinstance(config, SimulationConfig):
            steps = 1 / (config.control_rate * config.time_step)
            if steps < 1 - 1e-9 or abs(steps - round(steps)) > 1e-6:
                self.problems.append(f"key simulation.control_rate: a control period must be a whole number of "
                                     f"physics steps (time_step {config.time_step} s), found {steps:g} steps")
        return config

    def section_value(self, key: str, value: object) -> Any:
        if key == "planner.time_limit" and value is None:
            return None
        kind, check, what = _RULES[key]
        return self.typed(key, value, kind, check, what)

    def typed(self, key: str, value: object, kind: type, check: Callable[[Any], bool] | None = None,
              what: str = "") -> Any:
        """``value`` if it is of ``kind`` (bool is no number) and passes ``check``; else None and a problem."""
        expected = {int: "an integer", float: "a number", bool: "a boolean", str: "a string"}[kind]
        ok = isinstance(value, kind) and not (kind is not bool and isinstance(value, bool))
        if kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok:
            self.problems.append(f"key {key}: expected {expected}, found {_kind(value)} ({value!r})")
            return None
        if check is not None and not check(value):
            self.problems.append(f"key {key}: must be {what}, found {value!r}")
            return None
        return float(value) if kind is float else value  # type: ignore[arg-type]

    def path(self, key: str, value: object) -> Path:
        if not isinstance(value, str) or not value.strip():
            self.problems.append(f"key {key}: expected a path (a non-empty string), found {_kind(value)} ({value!r})")
            return Path()
        path = Path(value).expanduser()
        return path if path.is_absolute() else (self.base / path).resolve()

    def file(self, key: str, value: object) -> Path:
        problems = len(self.problems)
        path = self.path(key, value)
        if len(self.problems) == problems and not path.is_file():
            state = "is not a file" if path.exists() else "file not found"
            self.problems.append(f"key {key}: {state}: {path}")
        return path

    def faults(self, data: object) -> dict[str, float]:
        if data is None:
            return {}
        if not isinstance(data, dict):
            self.problems.append(f"key faults: expected a mapping of skill name to probability, found {_kind(data)}")
            return {}
        faults = {}
        for skill, p in data.items():
            if not isinstance(skill, str):
                self.problems.append(f"key faults: skill names must be strings, found {_kind(skill)} ({skill!r})")
                continue
            probability = self.typed(f"faults.{skill}", p, float)
            if probability is not None:
                faults[skill] = probability
        self.problems += [f"key faults.{skill}: probability must be between 0 and 1, found {p}"
                          for skill, p in _out_of_range(faults)]
        return faults
