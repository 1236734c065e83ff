"""A sweep's manifest: what was asked and where each seed stands, so that a killed sweep resumes.

``DIR/manifest.json`` holds the ``SweepSpec`` (the task, a digest of its settings and of the
files they name, the faults), the code version, and per seed its ``SeedState``, attempts and
the outcome that came back. It is rewritten (through a temporary file and a rename) after
every change, by the sweep's driver only: a sweep killed at any moment leaves a manifest
that was whole at its last change. A resumed sweep runs the seeds that have not ended
(``ENDED``): pending, running when the sweep was killed, failed or ended in an error.
"""

from __future__ import annotations

import enum
import hashlib
import json
import logging
import subprocess
import time
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import joinery
from joinery.errors import ConfigError

from .config import TaskConfig
from .episode import EpisodeOutcome
from .output import replace_text

log = logging.getLogger(__name__)

MANIFEST = "manifest.json"
FORMAT = 1


class SeedState(enum.StrEnum):
    """Where one seed of a sweep stands."""

    PENDING = "pending"
    """Not run yet, or stopped by Ctrl-C."""
    RUNNING = "running"
    """Handed to a worker (a sweep killed outright leaves it so)."""
    COMPLETE = "complete"
    """The run reached its goal."""
    INCOMPLETE = "incomplete"
    """The run ended short of its goal."""
    ERROR = "error"
    """The run ended with an error of the executive's own machinery (its record says which)."""
    FAILED = "failed"
    """The episode raised, or its worker died on every try: the outcome holds the error."""


ENDED = frozenset({SeedState.COMPLETE, SeedState.INCOMPLETE})
"""Seeds a resumed sweep leaves as they are."""


@dataclass(frozen=True)
class SweepSpec:
    """What a resumed sweep must share with the one it continues."""

    task: str
    """The task file's absolute path (a task given by its assembly file: the task's settings)."""
    digest: str
    """sha256 of the task's settings (but seed and output) and of every file they name."""
    faults: dict[str, float]
    gif: bool

    @staticmethod
    def of(config: TaskConfig) -> SweepSpec:
        """The spec of a sweep of ``config`` (the task file however it was named: its contents count)."""
        settings = {k: v for k, v in config.as_dict().items() if k not in ("path", "seed", "output")}
        digest = hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode())
        if config.path is not None:
            digest.update(b"task file\0" + config.path.read_bytes())
        for path in sorted(_named_files(settings)):
            digest.update(path.encode() + b"\0" + Path(path).read_bytes())
        return SweepSpec(task=str(config.path.resolve() if config.path else config.task.as_dict()),
                         digest=digest.hexdigest(), faults=dict(config.faults), gif=config.simulation.gif)

    def differences(self, other: SweepSpec) -> list[str]:
        """Why a sweep of ``other`` cannot continue this one (empty: it can)."""
        found = []
        if other.faults != self.faults:
            found.append(f"faults {other.faults} differ from the sweep's {self.faults}")
        if other.gif != self.gif:
            found.append(f"--gif {'on' if other.gif else 'off'} differs from the sweep's")
        if other.digest != self.digest and not found:
            found.append(f"the task ({other.task}) or a file it names changed since the sweep began ({self.task})")
        return found


def _named_files(value: Any) -> Iterable[str]:
    """The paths of existing files among the strings in a JSON-like value."""
    if isinstance(value, Mapping):
        for item in value.values():
            yield from _named_files(item)
    elif isinstance(value, (list, tuple)):
        for item in value:
            yield from _named_files(item)
    elif isinstance(value, str) and value and Path(value).is_file():
        yield value


@dataclass(frozen=True)
class SeedEntry:
    """One seed in the manifest."""

    state: SeedState = SeedState.PENDING
    attempts: int = 0
    """Times a sweep handed the seed to a worker."""
    code_version: str | None = None
    """The code version of its last attempt."""
    outcome: EpisodeOutcome | None = None
    note: str | None = None
    """Why it stands where it does, when that is not in its outcome (interrupted, say)."""
    handed_out: float | None = None
    """Wall clock (``time.time()``, the driver's) when its last attempt was handed to a worker."""
    returned: float | None = None
    """Wall clock when the outcome of its last attempt came back."""

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "state": str(self.state)}

    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> SeedEntry:
        outcome = data.get("outcome")
        return SeedEntry(state=SeedState(data["state"]), attempts=data["attempts"],
                         code_version=data.get("code_version"), note=data.get("note"),
                         outcome=EpisodeOutcome.from_dict(outcome) if outcome else None,
                         handed_out=data.get("handed_out"), returned=data.get("returned"))

    @property
    def overhead(self) -> float | None:
        """Seconds the last attempt took beyond the episode's own in its worker: handing it out,
        starting or reaching the worker, bringing the outcome back (None: not known)."""
        if self.outcome is None or self.handed_out is None or self.returned is None or not self.outcome.seconds:
            return None
        return self.returned - self.handed_out - self.outcome.seconds


@dataclass
class Manifest:
    """The driver's copy of ``manifest.json`` (``save`` writes it)."""

    spec: SweepSpec
    code_version: str
    seeds: dict[int, SeedEntry] = field(default_factory=dict)

    def include(self, seeds: Iterable[int]) -> None:
        """Add seeds the sweep did not have yet (pending)."""
        for seed in seeds:
            self.seeds.setdefault(seed, SeedEntry())

    def to_run(self, seeds: Iterable[int]) -> list[int]:
        """Those of ``seeds`` that have not ended, in order."""
        return [s for s in sorted(set(seeds)) if self.seeds[s].state not in ENDED]

    def started(self, seed: int) -> None:
        entry = self.seeds[seed]
        self.seeds[seed] = replace(entry, state=SeedState.RUNNING, attempts=entry.attempts + 1,
                                   code_version=self.code_version, note=None, handed_out=time.time(), returned=None)

    def ended(self, seed: int, outcome: EpisodeOutcome) -> None:
        self.seeds[seed] = replace(self.seeds[seed], state=SeedState(outcome.status), outcome=outcome,
                                   returned=time.time())

    def interrupted(self) -> None:
        """Ctrl-C: every running seed is pending again."""
        for seed, entry in self.seeds.items():
            if entry.state is SeedState.RUNNING:
                self.seeds[seed] = replace(entry, state=SeedState.PENDING, note="interrupted (Ctrl-C)")

    def counts(self) -> dict[str, int]:
        """Seeds per state (every state, in the enum's order)."""
        states = [e.state for e in self.seeds.values()]
        return {str(s): states.count(s) for s in SeedState}

    def as_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "spec": asdict(self.spec), "code_version": self.code_version,
                "counts": self.counts(), "seeds": {str(s): e.as_dict() for s, e in sorted(self.seeds.items())}}

    def save(self, directory: Path) -> Path:
        return replace_text(Path(directory) / MANIFEST, json.dumps(self.as_dict(), indent=1) + "\n")

    @staticmethod
    def load(directory: Path, code_version: str) -> Manifest:
        """The manifest in ``directory`` (``ConfigError`` when it cannot be read); the sweep now
        runs ``code_version``."""
        path = Path(directory) / MANIFEST
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("format") != FORMAT:
                raise ValueError(f"format {data.get('format')!r}, expected {FORMAT}")
            seeds = {int(s): SeedEntry.from_dict(e) for s, e in data["seeds"].items()}
            spec = SweepSpec(**data["spec"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ConfigError(str(path), [f"not a readable sweep manifest: {exc}"]) from exc
        if data["code_version"] != code_version:
            log.warning("%s: the sweep began with joinery %s, it goes on with %s", path, data["code_version"],
                        code_version)
        return Manifest(spec=spec, code_version=code_version, seeds=seeds)


def code_version() -> str:
    """Joinery's version and, for a git checkout, its commit (``+dirty`` with uncommitted changes)."""
    version = joinery.__version__
    source = Path(joinery.__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(source), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(source), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return version
    return f"{version}+{commit}" + ("-dirty" if dirty else "")
