"""A sweep's manifest: what was asked and where each seed stands, so that a killed sweep resumes.

The manifest is two files in the sweep's directory, both written by the sweep's driver only:

- ``manifest.json``: the ``SweepSpec`` (the task, a digest of its settings and of the files
  they name, the faults), the code version, and per seed its ``SeedEntry`` (state, attempts,
  the outcome that came back). It is written whole (through a temporary file and a rename)
  when a sweep starts recording and when it stops, never once per episode;
- ``manifest.jsonl``: while a sweep records, one line per change of a seed's entry
  (``{"seed": N, "entry": {...}}``, the whole entry), appended and fsynced as it happens: an
  episode costs the same whatever the sweep's size. It is gone once ``manifest.json`` holds
  its changes.

Loading reads ``manifest.json`` and replays the log over it (a later line wins; a last line
torn by a kill is dropped), every key checked as a task file's are (``settings.parse``): any
problem is a ``ConfigError`` naming the file, the line and the key. A resumed sweep runs the
seeds that have not ended (``ENDED``): pending, running when the sweep was killed, failed or
ended in an error.
"""

from __future__ import annotations

import contextlib
import enum
import hashlib
import json
import logging
import os
import subprocess
import time
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import IO, Annotated, Any, Literal

from annotated_types import Ge

import joinery
from joinery.errors import ConfigError, RecordError
from joinery.settings import kind, parse

from .config import TaskConfig
from .episode import EpisodeOutcome
from .output import replace_text

log = logging.getLogger(__name__)

MANIFEST, LOG = "manifest.json", "manifest.jsonl"
FORMAT = 2
"""1: ``manifest.json`` rewritten on every change, no log (still read); 2: with the log."""
MAX_SEEDS = 100_000
"""Seeds one sweep holds at most (the driver keeps every seed's outcome in memory)."""


class SeedState(enum.StrEnum):
    """Where one seed of a sweep stands."""

    PENDING = "pending"
    """Not run yet, stopped by Ctrl-C or SIGTERM, or its record went missing."""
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
"""Seeds a resumed sweep leaves as they are (while their records are there)."""
RAN = frozenset({SeedState.COMPLETE, SeedState.INCOMPLETE, SeedState.ERROR})
"""Seeds whose last attempt ran the task: their outcome holds its summary."""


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
    """One seed in the manifest (``ValueError`` when its state and outcome disagree)."""

    state: SeedState = SeedState.PENDING
    attempts: Annotated[int, Ge(0)] = 0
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

    def __post_init__(self) -> None:
        if self.state is not SeedState.PENDING and self.attempts < 1:
            raise ValueError(f"a {self.state} seed was handed out at least once, found attempts {self.attempts}")
        if self.state in RAN and (self.outcome is None or self.outcome.status != self.state):
            found = "no outcome" if self.outcome is None else f"an outcome of status {self.outcome.status}"
            raise ValueError(f"a {self.state} seed needs the outcome of a run that ended so, found {found}")
        if self.state is SeedState.FAILED and (self.outcome is None or self.outcome.error is None):
            raise ValueError("a failed seed needs an outcome that holds its error")

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "state": str(self.state)}

    @property
    def overhead(self) -> float | None:
        """Seconds the last attempt took beyond the episode's own in its worker: handing it out,
        starting or reaching the worker, bringing the outcome back (None: not known)."""
        if self.outcome is None or self.handed_out is None or self.returned is None or not self.outcome.seconds:
            return None
        return self.returned - self.handed_out - self.outcome.seconds


@dataclass(frozen=True)
class _Stored:
    """``manifest.json`` as written (``counts`` is for its readers: it is derived)."""

    format: Literal[1, 2]
    spec: SweepSpec
    code_version: str
    seeds: dict[str, SeedEntry]
    counts: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class _Change:
    """A line of ``manifest.jsonl``: a seed's whole entry after a change."""

    seed: Annotated[int, Ge(0)]
    entry: SeedEntry


@dataclass
class Manifest:
    """The driver's copy of the manifest; changes are appended to its log while ``recording``."""

    spec: SweepSpec
    code_version: str
    seeds: dict[int, SeedEntry] = field(default_factory=dict)
    _log: IO[str] | None = field(default=None, repr=False, compare=False)

    def include(self, seeds: Iterable[int]) -> None:
        """Add seeds the sweep did not have yet (pending)."""
        for seed in seeds:
            self.seeds.setdefault(seed, SeedEntry())

    def to_run(self, seeds: Iterable[int]) -> list[int]:
        """Those of ``seeds`` that have not ended, in order."""
        return [s for s in sorted(set(seeds)) if self.seeds[s].state not in ENDED]

    def _set(self, seed: int, entry: SeedEntry) -> None:
        self.seeds[seed] = entry
        if self._log is not None:
            try:
                self._log.write(json.dumps({"seed": seed, "entry": entry.as_dict()}) + "\n")
                self._log.flush()
                os.fsync(self._log.fileno())
            except OSError as error:  # a full disk: the sweep cannot keep its word, so it stops saying which
                raise RecordError(f"sweep manifest {self._log.name}",
                                  [f"cannot write {self._log.name}: {error.strerror or error}"]) from error

    def started(self, seed: int) -> None:
        entry = self.seeds[seed]
        self._set(seed, replace(entry, state=SeedState.RUNNING, attempts=entry.attempts + 1,
                                code_version=self.code_version, note=None, handed_out=time.time(), returned=None))

    def ended(self, seed: int, outcome: EpisodeOutcome) -> None:
        self._set(seed, replace(self.seeds[seed], state=SeedState(outcome.status), outcome=outcome,
                                returned=time.time()))

    def interrupted(self, why: str = "Ctrl-C") -> None:
        """The sweep was stopped (``why``: Ctrl-C, SIGTERM): every running seed is pending again."""
        for seed, entry in list(self.seeds.items()):
            if entry.state is SeedState.RUNNING:
                self._set(seed, replace(entry, state=SeedState.PENDING, note=f"interrupted ({why})"))

    def again(self, seed: int, why: str) -> None:
        """Run ``seed`` again (pending) although it ended: ``why`` (its record is missing, say)."""
        self._set(seed, replace(self.seeds[seed], state=SeedState.PENDING, note=why))

    def counts(self) -> dict[str, int]:
        """Seeds per state (every state, in the enum's order)."""
        states = [e.state for e in self.seeds.values()]
        return {str(s): states.count(s) for s in SeedState}

    def as_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "spec": asdict(self.spec), "code_version": self.code_version,
                "counts": self.counts(), "seeds": {str(s): e.as_dict() for s, e in sorted(self.seeds.items())}}

    def save(self, directory: Path) -> Path:
        """Write ``manifest.json`` whole; the log's changes are in it then, and the log goes."""
        path = replace_text(Path(directory) / MANIFEST, json.dumps(self.as_dict(), indent=1) + "\n")
        (Path(directory) / LOG).unlink(missing_ok=True)
        return path

    @contextlib.contextmanager
    def recording(self, directory: Path) -> Iterator[Manifest]:
        """Save the manifest in ``directory`` (made), append each change to its log, save it again at
        the end (an error saving it then is logged, the error that ended the block goes on)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        self.save(directory)
        self._log = open(directory / LOG, "a", encoding="utf-8")  # noqa: SIM115 (closed at the end of the block)
        failed = True
        try:
            yield self
            failed = False
        finally:
            self._log.close()
            self._log = None
            try:
                self.save(directory)
            except OSError as exc:
                if not failed:
                    raise RecordError(f"sweep manifest {directory / MANIFEST}",
                                      [f"cannot write {directory / MANIFEST}: {exc.strerror or exc}"]) from exc
                log.error("%s: cannot write it (%s); its log %s holds every change", directory / MANIFEST,
                          exc.strerror or exc, directory / LOG)

    @staticmethod
    def load(directory: Path, code_version: str) -> Manifest:
        """The manifest in ``directory``, its log replayed (``ConfigError`` naming the file, line and
        key of every problem); the sweep now runs ``code_version``."""
        path = Path(directory) / MANIFEST
        data = _read_json(path)
        if not isinstance(data, dict):
            raise ConfigError(str(path), [f"not a sweep manifest: expected a JSON object, found {kind(data)}"])
        stored = parse(_Stored, data, str(path))
        wrong = [s for s in stored.seeds if not (s.isascii() and s.isdigit())]
        if wrong:
            raise ConfigError(str(path), [f"key seeds: seeds are numbers 0 and up, found "
                                          f"{', '.join(repr(s[:20]) for s in wrong[:5])}"])
        if len(stored.seeds) > MAX_SEEDS:
            raise ConfigError(str(path), [f"key seeds: {len(stored.seeds)} seeds, more than a sweep holds "
                                          f"(at most {MAX_SEEDS})"])
        seeds = {int(s): e for s, e in stored.seeds.items()}
        seeds.update(_replay(Path(directory) / LOG))
        if stored.code_version != code_version:
            log.warning("%s: the sweep began with joinery %s, it goes on with %s", path, stored.code_version,
                        code_version)
        return Manifest(spec=stored.spec, code_version=code_version, seeds=seeds)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_bytes())
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read the sweep manifest: {exc.strerror or exc}"]) from exc
    except ValueError as exc:  # JSON, or UTF-8
        raise ConfigError(str(path), [f"not a readable sweep manifest: {exc}"]) from exc


def _replay(path: Path) -> dict[int, SeedEntry]:
    """The last entry of each seed in the log at ``path`` (none when there is no log)."""
    try:
        lines = path.read_bytes().split(b"\n")
    except FileNotFoundError:
        return {}
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read the sweep's log: {exc.strerror or exc}"]) from exc
    tail = lines.pop()  # empty after a whole last line
    changes = []
    for number, line in enumerate(lines, 1):
        try:
            changes.append((number, json.loads(line)))
        except ValueError as exc:
            raise ConfigError(f"{path} line {number}", [f"not a JSON line: {exc}"]) from None
    if tail:  # a line without its newline: torn when it is no JSON (the sweep was killed as it wrote it)
        try:
            changes.append((len(lines) + 1, json.loads(tail)))
        except ValueError:
            log.warning("%s: line %d was torn as it was written: dropped", path, len(lines) + 1)
    entries: dict[int, SeedEntry] = {}
    for number, data in changes:
        source = f"{path} line {number}"
        if not isinstance(data, dict):
            raise ConfigError(source, [f"expected a JSON object, found {kind(data)}"])
        change = parse(_Change, data, source)
        entries[change.seed] = change.entry
    return entries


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
