"""One task run: load the domain's task, build its world, skills and tree, tick until done, report."""

from __future__ import annotations

import logging
import shutil
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from joinery.domains.api import EPISODE_MEMBERS, TASK_MEMBERS, Preparable, Task, missing
from joinery.domains.registry import DomainRegistry
from joinery.errors import ConfigError, DomainError, JoineryError, RecordError
from joinery.skills.registry import SkillRegistry

from .config import TaskConfig
from .faults import FaultInjector, unknown_faults
from .lock import OutputLock
from .output import resolved, stale_directories
from .record import RunRecord, RunStatus, Summary, check_output
from .recording import recorder
from .report import plot_completion
from .runtime import Runtime
from .signals import Terminated
from .tree import build_tree

log = logging.getLogger(__name__)

IDLE_TICK = 0.002
"""Pause (s) after a tick in which the world did not move (planning runs in a thread)."""


@contextmanager
def blamed(origin: str, call: str) -> Iterator[None]:
    """Name the domain plugin (``origin``) whose ``call`` raised something other than a Joinery error."""
    try:
        yield
    except JoineryError:
        raise
    except Exception as error:
        raise DomainError(f"{origin}: {call} raised {type(error).__name__}: {error}") from error


def check_skills(config: TaskConfig, task: Task, skills: SkillRegistry) -> None:
    """Refuse a run whose fine actions lack a skill, or whose faults name no skill (before any work)."""
    source = str(config.path or "command line")
    problems = []
    missing = skills.missing(task.skills, config.domain)
    if missing:
        why = f" (plugins that failed to load: {'; '.join(skills.load_errors)})" if skills.load_errors else ""
        problems.append(f"domain {config.domain} needs skills that are not installed: {', '.join(missing)}{why}")
    for fault in unknown_faults(config.faults, task.skills):
        problems.append(f"faults: {fault} is not a skill of domain {config.domain} "
                        f"(skills: {', '.join(sorted(task.skills))})")
    if problems:
        raise ConfigError(source, problems)


def run_task(config: TaskConfig, progress: Callable[[str], None] = lambda text: None,
             skills: SkillRegistry | None = None) -> Summary:
    """Plan and carry out ``config``'s task in simulation; the record is written as it goes.

    Bad input (the task, the tree, missing skills, unknown faults, an output that is no
    record or that another command is writing) is refused with ``InputError`` before the
    world is built or any record is touched. Ctrl-C or SIGTERM stops the run: its record is
    finished (reason ``interrupted`` or ``terminated``) and the ``KeyboardInterrupt`` goes on
    to the caller. A domain plugin that raises is named (``DomainError``); record files that
    could not be written are named (``RecordError``) once what could be written is in place.
    """
    domains = DomainRegistry.discover()
    origin = domains.origin(config.domain)
    with blamed(origin, "load"):
        task = config.load(domains)
    checked(origin, "task", task, TASK_MEMBERS)
    skills = skills or SkillRegistry.discover()
    check_skills(config, task, skills)
    source = str(config.path or "command line")
    out = resolved(config.output)
    with OutputLock(out, source):
        check_output(out, source)
        for stale in stale_directories(out, "running"):
            progress(f"removing {stale}: the unfinished record of a run that was killed")
            shutil.rmtree(stale, ignore_errors=True)
        return _run(config, task, skills, out, origin, progress, domains)


def checked(origin: str, what: str, item: Any, members: tuple[str, ...]) -> None:
    """Refuse a domain's ``Task`` or ``Episode`` that lacks a member of the contract, naming each."""
    absent = missing(item, members)
    if absent:
        raise DomainError(f"{origin}: its {what} ({type(item).__name__}) lacks {', '.join(absent)} "
                          f"(domains.api.{what.capitalize()})")


def _run(config: TaskConfig, task: Task, skills: SkillRegistry, out: Path, origin: str,
         progress: Callable[[str], None], domains: DomainRegistry) -> Summary:
    if isinstance(task, Preparable):  # made before the tree starts: no tick blocks on it
        with blamed(origin, "prepare"):
            task.prepare(progress)
    tree = build_tree(config, domains)
    sim = config.simulation
    with blamed(origin, "start"):
        episode = task.start(sim, config.seed)
    try:
        checked(origin, "episode", episode, EPISODE_MEMBERS)
    except DomainError:
        if callable(close := getattr(episode, "close", None)):
            close()
        raise
    world = episode.world
    record = RunRecord(out, sim_clock=lambda: world.time)
    progress(f"record: {record.work_dir} (moved to {out} when the run ends)")
    for message in skills.load_errors:
        progress(f"warning: {message}")
        record.event("error", where="skills", message=message)
    with blamed(origin, "skill_context"):
        episode.skill_context  # noqa: B018 (made before the tree starts: a domain that fails here is named)
    runtime = Runtime(domain=config.domain, task=task, episode=episode, skills=skills, record=record,
                      options=config.planner, origin=origin,
                      faults=FaultInjector(dict(config.faults), np.random.default_rng(config.seed)),
                      progress=progress, recorder=recorder(task, world, sim, config.seed), frame_every=sim.frame_every)
    runtime.event("status", message="start", task=str(config.path), domain=config.domain, seed=config.seed,
                  faults=dict(config.faults), max_replans=config.max_replans)
    interrupt: KeyboardInterrupt | None = None
    try:
        try:
            tree.setup(timeout=30, runtime=runtime)
            _tick_to_end(tree, runtime, sim.sim_time_limit)
        except KeyboardInterrupt as stop:
            interrupt = stop
        finally:
            if tree.root.status is Status.RUNNING:  # a limit or Ctrl-C: stop a planner or skill still running
                tree.root.stop(Status.INVALID)
        with blamed(origin, "observe, progress or audit"):
            reached = episode.progress(episode.observe().fine)
            audit = episode.audit()
        disputed = _disputed(audit) if reached.complete else None
        status = RunStatus.COMPLETE if reached.complete and disputed is None else (
            RunStatus.ERROR if runtime.internal_errors else RunStatus.INCOMPLETE)
        completion, counts = reached.completion, dict(reached.counts)
        reason = (("terminated (SIGTERM)" if isinstance(interrupt, Terminated) else "interrupted") if interrupt
                  else disputed or _stop_reason(config, runtime, tree, reached.complete))
    except Exception as error:
        status, completion, counts, audit = RunStatus.ERROR, 0.0, {}, {}
        reason = (str(error) if isinstance(error, DomainError)
                  else f"the executive failed: {type(error).__name__}: {error} (traceback in the error event)")
        runtime.event("error", where="executive", message=traceback.format_exc())
    if runtime.recorder is not None:  # before the summary: the run's wall time includes its GIF
        gif = runtime.recorder.finish(record.path("run.gif"))
        if gif.unwritten is not None:
            record.note_unwritten("run.gif", gif.unwritten)
        if gif.error is not None:
            runtime.event("error", where="gif", message=gif.error)
        else:
            runtime.event("gif", frames=gif.frames, render_seconds=round(gif.render_seconds, 3))
    summary = Summary(status=status, completion=completion, counts=counts,
                      actions_executed=runtime.actions_executed, replans=runtime.replans,
                      plans_failed=runtime.plans_failed, failures=dict(runtime.failures),
                      sim_seconds=round(world.time, 3), wall_seconds=round(runtime.wall(), 3), seed=config.seed,
                      reason=reason, audit=audit)
    runtime.event("status", message=str(status), completion=summary.completion, reason=reason)
    record.write_summary(summary)  # the record's truth: written before the pictures
    record.write_file("completion.png", lambda path: plot_completion(
        [(0.0, 0.0), *runtime.completion, (world.time, summary.completion)], path,
        f"{task.name} (seed {config.seed})"))
    record.close()
    episode.close()
    if interrupt is not None:
        raise interrupt
    if record.unwritten:
        kept = "" if "summary.json" in record.unwritten else f" (the summary: {str(status)})"
        raise RecordError(f"run record {out}", [*record.problems(), f"what was written is in {out}{kept}"])
    return summary


def _disputed(audit: Mapping[str, Any]) -> str | None:
    """Why a goal the run believes reached is not, by its own audit (None: the audit agrees or has no say)."""
    if audit.get("truth_complete") is not False:
        return None
    why = "; ".join(map(str, audit.get("contradicts") or [])) or "the audit's truth_complete is false"
    return f"the goal is believed reached, but the simulation's truth disagrees: {why}"


def _tick_to_end(tree: py_trees.trees.BehaviourTree, runtime: Runtime, sim_time_limit: float) -> None:
    """Tick until the tree succeeds or fails, or the simulated time limit is reached."""
    world = runtime.world
    while world.time < sim_time_limit:
        steps = world.steps
        tree.tick()
        if tree.root.status in (Status.SUCCESS, Status.FAILURE):
            return
        if world.steps == steps:
            time.sleep(IDLE_TICK)  # the planner is thinking: leave it the interpreter


def _stop_reason(config: TaskConfig, runtime: Runtime, tree: py_trees.trees.BehaviourTree, complete: bool) -> str:
    """Why the run stopped, in words (the final event and the summary carry it)."""
    last = f"; last: {runtime.last_failure}" if runtime.last_failure else ""
    if complete:
        return "the goal is reached"
    if runtime.world.time >= config.simulation.sim_time_limit:
        return f"the simulated time limit of {config.simulation.sim_time_limit:g} s is reached{last}"
    if tree.root.status is Status.FAILURE:
        if runtime.last_failure and runtime.last_failure.startswith("no plan"):
            return f"{runtime.last_failure}, after {runtime.replans} replan(s)"
        if runtime.replans >= config.max_replans:
            return f"the replan budget is spent ({runtime.replans} of {config.max_replans}){last}"
        return f"the tree failed{last}"
    return f"the plan is carried out but the goal is not reached{last}"
