"""One task run: load the domain's task, build its world, skills and tree, tick until done, report."""

from __future__ import annotations

import logging
import time
import traceback
from collections.abc import Callable

import numpy as np
import py_trees
from py_trees.common import Status

from joinery.domains.api import DomainTask, Preparable
from joinery.errors import ConfigError
from joinery.skills.registry import SkillRegistry

from .config import TaskConfig
from .faults import FaultInjector, unknown_faults
from .record import RunRecord, RunStatus, Summary, check_output
from .recording import recorder
from .report import plot_completion
from .runtime import Runtime
from .tree import build_tree

log = logging.getLogger(__name__)

IDLE_TICK = 0.002
"""Pause (s) after a tick in which the world did not move (planning runs in a thread)."""


def check_skills(config: TaskConfig, task: DomainTask, skills: SkillRegistry) -> None:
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
    record) is refused with ``InputError`` before the world is built or any record is
    touched. Ctrl-C stops the run: its record is finished (reason ``interrupted``) and
    the ``KeyboardInterrupt`` goes on to the caller.
    """
    task = config.load()
    skills = skills or SkillRegistry.discover()
    check_skills(config, task, skills)
    check_output(config.output, str(config.path or "command line"))
    if isinstance(task, Preparable):  # made before the tree starts: no tick blocks on it
        task.prepare(progress)
    tree = build_tree(config)
    sim = config.simulation
    world = task.build_world(sim, config.seed)
    record = RunRecord(config.output, sim_clock=lambda: world.time)
    progress(f"record: {record.work_dir} (moved to {config.output} when the run ends)")
    for message in skills.load_errors:
        record.event("error", where="skills", message=message)
    runtime = Runtime(domain=config.domain, task=task, world=world, skills=skills,
                      skill_context=task.skill_context(world, np.random.default_rng(config.seed + 1)),
                      record=record, options=config.planner,
                      faults=FaultInjector(dict(config.faults), np.random.default_rng(config.seed)),
                      progress=progress, recorder=recorder(task, world, sim, config.seed), frame_every=sim.frame_every)
    runtime.event("status", message="start", task=str(config.path), domain=config.domain, seed=config.seed,
                  faults=dict(config.faults), max_replans=config.max_replans)
    interrupted = False
    try:
        try:
            tree.setup(timeout=30, runtime=runtime)
            _tick_to_end(tree, runtime, sim.sim_time_limit)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if tree.root.status is Status.RUNNING:  # a limit or Ctrl-C: stop a planner or skill still running
                tree.root.stop(Status.INVALID)
        reached = task.progress(task.observe(world).fine)
        status = RunStatus.COMPLETE if reached.complete else (
            RunStatus.ERROR if runtime.internal_errors else RunStatus.INCOMPLETE)
        completion, counts, audit = reached.completion, dict(reached.counts), task.audit(world)
        reason = "interrupted" if interrupted else _stop_reason(config, runtime, tree, reached.complete)
    except Exception:
        status, completion, counts, audit = RunStatus.ERROR, 0.0, {}, {}
        reason = "the executive failed (traceback in the error event)"
        runtime.event("error", where="executive", message=traceback.format_exc())
    if runtime.recorder is not None:  # before the summary: the run's wall time includes its GIF
        gif = runtime.recorder.finish(record.path("run.gif"))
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
    record.write_summary(summary)
    plot_completion([(0.0, 0.0), *runtime.completion, (world.time, summary.completion)],
                    record.path("completion.png"), f"{task.name} (seed {config.seed})")
    record.close()
    world.close()
    if interrupted:
        raise KeyboardInterrupt
    return summary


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
