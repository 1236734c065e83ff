"""``joinery sweep``: one episode per seed as a Ray task, each recorded under one directory, resumable.

A sweep in ``DIR`` leaves ``DIR/seed_N/`` (each episode's run record, as ``joinery run``
writes it), ``DIR/manifest.json`` and, while it runs, its log ``DIR/manifest.jsonl``
(``executive.manifest``: each episode's start and end appended as they happen) and, at its
end or on Ctrl-C or SIGTERM, ``DIR/sweep.json`` (``executive.aggregate``: the figures, and
the manifest's seeds). One sweep at a time writes ``DIR``: it holds ``DIR``'s
``OutputLock`` from its checks to its end, so a second sweep, or a resume, of a sweep still
running is refused. Everything is checked before Ray starts: the task (loaded, with its
skills and faults), the seeds (at most ``MAX_SEEDS``), the output directory and, to
resume, the manifest (every key) and that its task, faults and GIF setting are the ones
given; a resume also runs again the ended seeds whose records are missing or unfinished,
and reports records the manifest lacks. A domain task that needs models made first makes
them then (``Preparable``). Nothing is written before Ray is up: a cluster that cannot be
reached leaves no sweep behind.
"""

from __future__ import annotations

import json
import logging
import os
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
from .lock import OutputLock
from .manifest import ENDED, MANIFEST, MAX_SEEDS, Manifest, SeedEntry, SweepSpec, code_version
from .output import directory_problems, record_problems, replace_text, resolved
from .progress import SweepProgress
from .record import SUMMARY
from .run import check_skills
from .signals import Terminated

log = logging.getLogger(__name__)

FIGURES = "sweep.json"
SEEDS = re.compile(r"(\d{1,18})(?:-(\d{1,18}))?")
RECORD = re.compile(r"seed_(0|[1-9]\d*)")
"""The name of a seed's record directory (``seed_directory``)."""
LISTED = 10
"""Seeds named in a message about many."""
Episode = Callable[[TaskConfig, int, Path], EpisodeOutcome]


def parse_seeds(text: str) -> tuple[int, ...]:
    """``0-99``, ``7`` or ``0-9,20,30-39`` as sorted distinct seeds, at most ``MAX_SEEDS`` of them
    (``ConfigError`` otherwise, counted before any is made)."""
    ranges = []
    for part in text.split(","):
        match = SEEDS.fullmatch(part.strip())
        if match is None:
            raise ConfigError("command line", [f"--seeds {text[:80]}: expected seeds such as 0-99, 7 or "
                                               "0-9,20,30-39"])
        first, last = int(match[1]), int(match[2] or match[1])
        if last < first:
            raise ConfigError("command line", [f"--seeds {text[:80]}: the range {part.strip()} runs backwards"])
        ranges.append((first, last))
    count, reached = 0, -1
    for first, last in sorted(ranges):  # the ranges merged: each seed counted once
        count += max(0, last - max(first, reached + 1) + 1)
        reached = max(reached, last)
    if count > MAX_SEEDS:
        raise ConfigError("command line", [f"--seeds {text[:80]}: {count} seeds, more than a sweep holds "
                                           f"(at most {MAX_SEEDS}): split them into sweeps of {MAX_SEEDS} or fewer, "
                                           "each with its own --out"])
    seeds: set[int] = set()
    for first, last in ranges:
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


def _command_line_problems(request: SweepRequest) -> list[str]:
    """What is wrong with the request before its output is looked at (its lock taken)."""
    problems = list(request.cluster.problems())
    if request.seeds is None and not request.resume:
        problems.append("--seeds is needed to start a sweep (e.g. --seeds 0-19)")
    out = request.out
    return problems + directory_problems(f"--out {out} (its lock goes in {out.parent})", out.parent)


def open_sweep(request: SweepRequest) -> tuple[Manifest, list[int]]:
    """Check the request (``ConfigError``; its output's lock held by the caller) and make the task's
    models; return the manifest (not written yet) and the seeds to run."""
    config, out = request.config, request.out
    source = str(config.path or "command line")
    problems = record_problems(f"--out {out}", out, MANIFEST, "sweep (manifest)")
    holds_sweep = (out / MANIFEST).is_file()
    if request.resume and not holds_sweep:
        problems.append(f"--resume: {out} holds no sweep ({MANIFEST}) to resume")
    if not request.resume and holds_sweep:
        problems.append(f"--out {out} holds a sweep already: --resume continues it, another --out starts a new one")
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
        reconcile(manifest, out)
    else:
        manifest = Manifest(spec=spec, code_version=version)
    seeds = request.seeds if request.seeds is not None else tuple(manifest.seeds)
    total = len(manifest.seeds.keys() | set(seeds))
    if total > MAX_SEEDS:
        raise ConfigError("command line", [f"--seeds: the sweep would hold {total} seeds, more than a sweep holds "
                                           f"(at most {MAX_SEEDS}): start another sweep with another --out"])
    manifest.include(seeds)
    if isinstance(task, Preparable):
        log.info("%s: preparing the task's models before the workers start", source)
        task.prepare(lambda line: log.warning("%s: %s", source, line))
    return manifest, manifest.to_run(seeds)


def reconcile(manifest: Manifest, out: Path) -> None:
    """Make the manifest agree with the records in ``out``: an ended seed whose record is missing or
    unfinished runs again; records of seeds the manifest lacks are reported (and left as they are)."""
    again = {}
    for seed, entry in manifest.seeds.items():
        if entry.state in ENDED:
            why = _record_problem(seed_directory(out, seed), entry)
            if why is not None:
                manifest.again(seed, f"run again: {why}")
                again[seed] = why
    if again:
        log.warning("%s: %d ended seeds run again, their records are not those the manifest holds: %s", out,
                    len(again), _listed(f"{seed} ({why})" for seed, why in sorted(again.items())))
    on_disk = {int(m[1]) for m in map(RECORD.fullmatch, os.listdir(out)) if m is not None}
    unknown = sorted(on_disk - manifest.seeds.keys())
    if unknown:
        log.warning("%s: %d records of seeds the manifest does not hold, left as they are (--seeds with them "
                    "runs them again): %s", out, len(unknown),
                    _listed(seed_directory(out, seed).name for seed in unknown))


def _record_problem(record: Path, entry: SeedEntry) -> str | None:
    """Why the record at ``record`` is not the one the manifest's ``entry`` says ended (None: it is)."""
    if not record.is_dir():
        return f"{record.name}/ is missing"
    try:
        status = json.loads((record / SUMMARY).read_bytes()).get("status")
    except (OSError, ValueError, AttributeError):
        return f"{record.name}/ is unfinished (no readable {SUMMARY})"
    if status != entry.state:
        return f"{record.name}/{SUMMARY} says {str(status)[:20]}, the manifest {entry.state}"
    return None


def _listed(items: Any) -> str:
    shown = list(items)
    return ", ".join(shown[:LISTED]) + (f" and {len(shown) - LISTED} more" if len(shown) > LISTED else "")


def run_sweep(request: SweepRequest, episode: Episode = run_episode, progress: bool = True) -> dict[str, Any]:
    """Run the request's seeds (those not ended, to resume) and return the sweep's figures.

    Ctrl-C or SIGTERM stops the workers, leaves the running seeds pending in the manifest,
    writes the figures of what ended, and the ``KeyboardInterrupt`` goes on to the caller.
    """
    out = resolved(request.out)
    request = replace(request, out=out)
    problems = _command_line_problems(request)
    if problems:
        raise ConfigError("command line", problems)
    with OutputLock(out):
        return _sweep(request, episode, progress)


def _sweep(request: SweepRequest, episode: Episode, progress: bool) -> dict[str, Any]:
    out = request.out
    manifest, todo = open_sweep(request)
    calls = [(request.config, seed, seed_directory(out, seed)) for seed in todo]
    ended = sum(e.state in ENDED for e in manifest.seeds.values())
    log.info("%s: %d seeds to run, %d ended before", out, len(todo), ended)
    shown = SweepProgress(len(manifest.seeds), ended) if progress else None
    recorded = False
    try:
        with Cluster(request.cluster) as cluster, manifest.recording(out):  # Ray is there: the sweep starts
            recorded = True
            if shown is not None:
                shown.began(len(todo), cluster.slots, request.cluster.address or "this machine", cluster.start_seconds)
            try:
                for index, result in cluster.map_unordered(episode, calls,
                                                           on_start=lambda i: manifest.started(todo[i])):
                    outcome = result if isinstance(result, EpisodeOutcome) else _lost(todo[index], result)
                    manifest.ended(todo[index], outcome)
                    if shown is not None:
                        shown.ended(outcome)
            except KeyboardInterrupt as stop:
                manifest.interrupted("SIGTERM" if isinstance(stop, Terminated) else "Ctrl-C")
                raise
    except KeyboardInterrupt:
        if recorded:  # else Ray was still starting: nothing was written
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
