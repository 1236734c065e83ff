"""End to end: the whole D1 fine plan executed by the built-in skills (slow)."""

from __future__ import annotations

import logging
import time

import numpy as np
import pytest

from joinery.planners.pipeline import plan_task
from joinery.planners.result import PlanStatus
from joinery.skills.api import SkillCall
from joinery.skills.context import SkillContext
from joinery.skills.registry import SkillRegistry

log = logging.getLogger(__name__)


@pytest.mark.slow
def test_d1_fine_plan_builds_the_assembly_faster_than_real_time(d1_reachable):
    plan = plan_task(d1_reachable)
    assert plan.status is PlanStatus.SOLVED
    registry = SkillRegistry.discover()
    context = SkillContext.create(d1_reachable, seed=0)
    world = context.world
    failures = []
    started = time.perf_counter()
    for action in plan.fine:
        run = registry.get(action.name).run(context, SkillCall(action.name, action.args))
        try:
            while True:
                next(run)
                world.step()
        except StopIteration as stop:
            if not stop.value.success:
                failures.append(f"{action.step} {action}: {stop.value.message}")
    wall = time.perf_counter() - started
    factor = world.time / wall
    log.info("D1: %d actions, %.1f s simulated in %.1f s: %.1fx real time", len(plan.fine), world.time, wall, factor)
    print(f"D1: {len(plan.fine)} actions, {world.time:.1f} s simulated in {wall:.1f} s wall: {factor:.1f}x real time")
    assert not failures, failures
    assert world.pinned == set(d1_reachable.assembly.pegs)
    for beam in d1_reachable.assembly.components:
        d, a = context.pose_error(beam)
        assert d <= 0.002 and a <= np.radians(2), beam
    assert factor >= 3.0
    world.close()
