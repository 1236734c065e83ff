"""End to end: the whole D1 fine plan executed by the built-in skills (slow)."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.domains.beams.skills.context import SkillContext
from joinery.planners.pipeline import plan_task
from joinery.planners.result import PlanStatus
from joinery.skills.api import SkillCall
from joinery.skills.registry import SkillRegistry


@pytest.mark.slow
def test_d1_fine_plan_builds_the_assembly(d1_reachable):
    plan = plan_task(d1_reachable)
    assert plan.status is PlanStatus.SOLVED
    registry = SkillRegistry.discover()
    context = SkillContext.create(d1_reachable, seed=0)
    world = context.world
    failures = []
    for action in plan.fine:
        run = registry.get(action.name, "beams").run(context, SkillCall(action.name, action.args))
        try:
            while True:
                next(run)
                world.step()
        except StopIteration as stop:
            if not stop.value.success:
                failures.append(f"{action.step} {action}: {stop.value.message}")
    assert not failures, failures
    assert world.pinned == set(d1_reachable.assembly.pegs)
    for beam in d1_reachable.assembly.components:
        d, a = context.pose_error(beam)
        assert d <= 0.002 and a <= np.radians(2), beam
    world.close()
