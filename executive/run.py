"""One task run: load the domain's task, build its world, skills and tree, tick until done, report."""

from __future__ import annotations

import logging
import time
import traceback
from collections.abc import Callable

import numpy as np
import py_trees

from joinery.domains.api import DomainTask
from joinery.errors import ConfigError
from joinery.skills.registry import SkillRegistry

from .config import TaskConfig
from .faults import FaultInjector, unknown_faults
from .record import RunRecord, RunStatus, Summary
from .report import plot_completion, write_gif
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

    Bad input (the task, missing skills, unknown faults) is refused with ``InputError``
    before the world is built or the record directory touched.
    """
    task = config.load()
    skills = skills or SkillRegistry.discover()
    check_skills(config, task, skills)
    tree = build_tree(config)
    sim = config.simulation
    world = task.build_world(sim, config.seed)
    record = RunRecord(config.output, sim_clock=lambda: world.time)
    for message in skills.load_errors:
        record.event("error", where="skills", message=message)
    runtime = Runtime(domain=config.domain, task=task, world=world, skills=skills,
                      skill_context=task.skill_context(world, np.random.default_rng(config.seed + 1)),
                      record=record, options=config.planner,
                      faults=FaultInjector(dict(config.faults), np.random.default_rng(config.seed)),
                      progress=progress, frame_every=sim.frame_every if sim.gif else 0.0)
    runtime.event("status", message="start", task=str(config.path), domain=config.domain, seed=config.seed,
                  faults=dict(config.faults))
    status = RunStatus.INCOMPLETE
    try:
        tree.setup(timeout=30, runtime=runtime)
        while world.time < sim.sim_time_limit:
            steps = world.steps
            tree.tick()
            if tree.root.status in (py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE):
                break
            if world.steps == steps:
                time.sleep(IDLE_TICK)  # the planner is thinking: leave it the interpreter
        if tree.root.status is py_trees.common.Status.RUNNING:  # the time limit: stop a planner or skill
            tree.root.stop(py_trees.common.Status.INVALID)
        progress_now = task.progress(task.observe(world).fine)
        status = RunStatus.COMPLETE if progress_now.complete else (
            RunStatus.ERROR if runtime.internal_errors else RunStatus.INCOMPLETE)
        completion, counts = progress_now.completion, dict(progress_now.counts)
    except Exception:
        status = RunStatus.ERROR
        runtime.event("error", where="executive", message=traceback.format_exc())
        completion, counts = 0.0, {}
    summary = Summary(status=status, completion=completion, counts=counts,
                      actions_executed=runtime.actions_executed, replans=runtime.replans,
                      failures=dict(runtime.failures), sim_seconds=round(world.time, 3),
                      wall_seconds=round(runtime.wall(), 3), seed=config.seed)
    runtime.event("status", message=str(status), completion=summary.completion)
    record.write_summary(summary)
    if runtime.frames:
        write_gif(runtime.frames, config.output / "run.gif", sim.frame_every)
    plot_completion([(0.0, 0.0), *runtime.completion, (world.time, summary.completion)],
                    config.output / "completion.png", f"{task.name} (seed {config.seed})")
    record.close()
    world.close()
    return summary
