"""One task run: build the world, the skills and the tree, tick until done, report."""

from __future__ import annotations

import logging
import time
import traceback
from collections.abc import Callable

import numpy as np
import py_trees

from joinery.domains.beams.task import BeamTask
from joinery.skills.context import SkillContext
from joinery.skills.registry import SkillRegistry
from joinery.skills.sim.world import SimSettings, SimWorld

from .behaviours import observe_world
from .config import TaskConfig
from .faults import FaultInjector
from .observe import Observer
from .record import RunRecord, Summary
from .report import plot_completion, write_gif
from .runtime import Runtime
from .tree import build_tree

log = logging.getLogger(__name__)

IDLE_TICK = 0.002
"""Pause (s) after a tick in which the world did not move (planning runs in a thread)."""


def run_task(config: TaskConfig, progress: Callable[[str], None] = lambda text: None) -> Summary:
    """Plan and build ``config``'s assembly in simulation; the record is written as it goes."""
    task = BeamTask.load(config.assembly, config.beams)
    sim = config.simulation
    world = SimWorld(task, SimSettings(gui=sim.gui, time_step=sim.time_step, control_rate=sim.control_rate), config.seed)
    record = RunRecord(config.output, sim_clock=lambda: world.time)
    rng = np.random.default_rng(config.seed)
    registry = SkillRegistry.discover()
    for message in registry.load_errors:
        record.event("error", where="skills", message=message)
    runtime = Runtime(task=task, world=world, skills=registry,
                      skill_context=SkillContext(world=world, task=task, rng=np.random.default_rng(config.seed + 1)),
                      record=record, observer=Observer(task),
                      options=config.planner.plan_options(),
                      faults=FaultInjector(dict(config.faults), rng), progress=progress,
                      frame_every=sim.frame_every if sim.gif else 0.0)
    runtime.event("status", message="start", task=str(config.path), seed=config.seed)
    status = "incomplete"
    try:
        tree = build_tree(config)
        tree.setup(timeout=30, runtime=runtime)
        while world.time < sim.sim_time_limit:
            steps = world.steps
            tree.tick()
            if tree.root.status in (py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE):
                break
            if world.steps == steps:
                time.sleep(IDLE_TICK)  # the planner is thinking: leave it the interpreter
        observed = observe_world(runtime).fine
        fastened = sum(1 for f in observed if f[0] == "fastened_f")
        placed = sum(1 for f in observed if f[0] == "in_assembly" and f[1] in task.assembly.components
                     and ("misaligned", f[1]) not in observed)
        complete = fastened == len(task.assembly.connections) and placed == len(task.assembly.components)
        status = "complete" if complete else "incomplete"
    except Exception:
        status = "error"
        runtime.event("error", where="executive", message=traceback.format_exc())
        observed = frozenset()
        fastened = placed = 0
    summary = Summary(status=status, connections_fastened=fastened, connections_total=len(task.assembly.connections),
                      beams_placed=placed, beams_total=len(task.assembly.components),
                      actions_executed=runtime.actions_executed, replans=runtime.replans,
                      failures=dict(runtime.failures), sim_seconds=round(world.time, 3),
                      wall_seconds=round(runtime.wall(), 3), seed=config.seed)
    runtime.event("status", message=status, completion=summary.completion)
    record.write_summary(summary)
    if runtime.frames:
        write_gif(runtime.frames, config.output / "run.gif", sim.frame_every)
    plot_completion([(0.0, 0.0), *runtime.completion, (world.time, summary.completion)],
                    config.output / "completion.png", f"{task.name} (seed {config.seed})")
    record.close()
    world.close()
    return summary
