"""``joinery sweep``: one episode per seed as a Ray task, each recorded under one directory, resumable.

A sweep in ``DIR`` leaves ``DIR/seed_N/`` (each episode's run record, as ``joinery run``
writes it), ``DIR/manifest.json`` (``executive.manifest``: rewritten as each episode
starts and ends) and, at its end or on Ctrl-C, ``DIR/sweep.json`` (``executive.aggregate``:
the figures, and the manifest's seeds). Everything is checked before Ray starts: the task
(loaded, with its skills and faults), the seeds, the output directory and, to resume,
that the manifest's task, faults and GIF setting are the ones given; a domain task that
needs models made first makes them then (``Preparable``). Nothing is written before Ray is
up: a cluster that cannot be reached leaves no sweep behind.
"""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from joinery.domains.api import Preparable
from joinery.errors import ConfigError
from joinery.skills.registry import SkillRegistry

from .aggregate import aggregate
from .cluster import CallFailure, Cluster, ClusterOptions
from .config import TaskConfig
from .episode import EpisodeOutcome, run_episode
from .manifest import ENDED, MANIFEST, Manifest, SweepSpec, code_version
from .output import record_problems, replace_text
from .progress import SweepProgress
from .run import check_skills

log = logging.getLogger(__name__)

FIGURES = "sweep.json"
SEEDS = re.compile(r"(\d+)(?:-(\d+))?")
Episode = Callable[[TaskConfig, int, Path], EpisodeOutcome]


def parse_seeds(text: str) -> tuple[int, ...]:
    """``0-99``, ``7`` or ``0-9,20,30-39`` as sorted distinct seeds (``ConfigError`` otherwise)."""
    seeds: set[int] = set()
    for part in text.split(","):
        match = SEEDS.fullmatch(part.strip())
        if match is None:
            raise ConfigError("command line", [f"--seeds {text}: expected seeds such as 0-99, 7 or 0-9,20,30-39"])
        first, last = int(match[1]), int(match[2] or match[1])
        if last < first:
            raise ConfigError("command line", [f"--seeds {text}: the range {part.strip()} runs backwards"])
        seeds.update(range(first, last + 1))
    return tuple(sorted(seeds))


def seed_directory(out: Path, seed: int) -> Path:
    return out / f"seed_{seed}"


@dataclass(frozen=True)
class SweepRequest:
    """A sweep as asked for. ``seeds`` None: the seeds of the sweep being resumed."""

    config: TaskConfig
    out: Path
    seeds: tuple[int, ...] | None = None
    resume: bool = False
    cluster: ClusterOptions = ClusterOptions()


def open_sweep(request: SweepRequest) -> tuple[Manifest, list[int]]:
    """Check the request (``ConfigError``) and make the task's models; return the manifest (not
    written yet) and the seeds to run."""
    config, out = request.config, request.out
    source = str(config.path or "command line")
    problems = list(request.cluster.problems())
    problems += record_problems(f"--out {out}", out, MANIFEST, "sweep (manifest)")
    holds_sweep = (out / MANIFEST).is_file()
    if request.resume and not holds_sweep:
        problems.append(f"--resume: {out} holds no sweep ({MANIFEST}) to resume")
    if not request.resume and holds_sweep:
        problems.append(f"--out {out} holds a sweep already: --resume continues it, another --out starts a new one")
    if request.seeds is None and not request.resume:
        problems.append("--seeds is needed to start a sweep (e.g. --seeds 0-19)")
    if problems:
        raise ConfigError("command line", problems)
    task = config.load()
    check_skills(config, task, SkillRegistry.discover())
    spec = SweepSpec.of(config)
    version = code_version()
    if request.resume:
        manifest = Manifest.load(out, version)
        differences = manifest.spec.differences(spec)
        if differences:
            raise ConfigError(str(out / MANIFEST), [f"cannot resume: {d}" for d in differences])
    else:
        manifest = Manifest(spec=spec, code_version=version)
    seeds = request.seeds if request.seeds is not None else tuple(manifest.seeds)
    manifest.include(seeds)
    if isinstance(task, Preparable):
        log.info("%s: preparing the task's models before the workers start", source)
        task.prepare()
    return manifest, manifest.to_run(seeds)


def run_sweep(request: SweepRequest, episode: Episode = run_episode, progress: bool = True) -> dict[str, Any]:
    """Run the request's seeds (those not ended, to resume) and return the sweep's figures.

    Ctrl-C stops the workers, leaves the running seeds pending in the manifest, writes the
    figures of what ended, and the ``KeyboardInterrupt`` goes on to the caller.
    """
    out = request.out.absolute()
    request = replace(request, out=out)
    manifest, todo = open_sweep(request)
    calls = [(request.config, seed, seed_directory(out, seed)) for seed in todo]
    ended = sum(e.state in ENDED for e in manifest.seeds.values())
    log.info("%s: %d seeds to run, %d ended before", out, len(todo), ended)
    shown = SweepProgress(len(manifest.seeds), ended) if progress else None

    def started(index: int) -> None:
        manifest.started(todo[index])
        manifest.save(out)

    try:
        with Cluster(request.cluster) as cluster:
            out.mkdir(parents=True, exist_ok=True)  # Ray is there: the sweep starts
            manifest.save(out)
            if shown is not None:
                shown.began(len(todo), cluster.slots, request.cluster.address or "this machine", cluster.start_seconds)
            for index, result in cluster.map_unordered(episode, calls, on_start=started):
                outcome = result if isinstance(result, EpisodeOutcome) else _lost(todo[index], result)
                manifest.ended(todo[index], outcome)
                manifest.save(out)
                if shown is not None:
                    shown.ended(outcome)
    except KeyboardInterrupt:
        if (out / MANIFEST).is_file():  # else Ray was still starting: nothing was written
            manifest.interrupted()
            manifest.save(out)
            write_figures(out, manifest)
        raise
    finally:
        if shown is not None:
            shown.close()
    return write_figures(out, manifest)


def _lost(seed: int, failure: CallFailure) -> EpisodeOutcome:
    """The outcome of an episode that never returned one (its worker died, it could not start)."""
    return EpisodeOutcome(seed=seed, error=failure.error, traceback=failure.traceback)


def write_figures(out: Path, manifest: Manifest) -> dict[str, Any]:
    """Write ``sweep.json`` (the figures, and the manifest as it stands) and return the figures."""
    figures = aggregate(manifest.seeds)
    replace_text(out / FIGURES, json.dumps({"figures": figures, "manifest": manifest.as_dict()}, indent=1) + "\n")
    return figures
