"""One rule for "stowed": the robot's pocket look and the audit judge alike; where the belief claims
more than the simulation's truth shows, the audit says so (the summary carries it)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from .test_belief import _tool
from .test_settings import _read, _section

BRUSH = (math.sqrt(0.0129**2 - 0.0055**2), math.radians(0.1), 0.0047)
"""Issue 24, item 13: tidy_4 with drops, seed 7002, the brush upside down ended 12.9 mm from its pocket
pose, its centre 5.5 mm low (11.7 mm off horizontally), 0.1° turned, standing 4.7 mm high."""


@pytest.mark.parametrize(("horizontal", "yaw", "standing"), [
    BRUSH, (0.009, math.radians(9), 0.009), (0.0101, 0.0, 0.0), (0.0, math.radians(10.5), 0.0), (0.0, 0.0, 0.0105)])
def test_the_pocket_look_and_the_audit_judge_stowed_by_one_rule(tooltidy, horizontal, yaw, standing):
    look = tooltidy.perception.perceiving.PocketLook(tooltidy.scene.Placement(0.3, 0.2, 0.0), horizontal, yaw, 500,
                                                     standing=standing)
    truth = tooltidy.cell.world.StowError(horizontal, yaw, 0.0, 0.0, standing)  # at rest
    judged = tooltidy.cell.stowing.stowed(horizontal, yaw, standing)
    assert tooltidy.skills.looking.seen_stowed(look) == truth.stowed == judged
    assert judged == (not tooltidy.cell.stowing.why_not(horizontal, yaw, standing))
    assert judged is ((horizontal, yaw, standing) == (0.009, math.radians(9), 0.009))


def test_a_goal_believed_reached_that_the_truth_contradicts_is_named_by_the_audit(tooltidy):
    settings = _read(tooltidy, _section("tidy_4"), "tidy_4.yaml")
    task = tooltidy.plugin.TidyDomain().load(settings)
    episode = task.start(tooltidy.cell.world.TIDY_SIMULATION, 0)
    world = episode.world
    try:
        context = episode.skill_context
        assert episode.progress(frozenset()).counts == {"tools_stowed": 0, "tools_total": 4, "handovers_done": 0,
                                                        "handovers_total": 0}
        pockets = {p.tool: p for p in task.pockets}
        in_pocket = "hammer_1"
        world.set_pose(in_pocket, world.pocket_pose(in_pocket).shifted(np.array([0.0, 0.0, 0.001])))
        belief = context.belief
        belief.explored = True
        for name, pocket in pockets.items():  # the belief has every tool stowed; only the hammer is
            belief.tools[name] = replace(_tool(tooltidy, name, pocket.rest.x, pocket.rest.y, 0.0), pocket=pocket.name)
            belief.finish(name, tooltidy.perception.belief.STOWED)
        assert episode.progress(episode.observe().fine).complete  # what the run's status goes by
        audit = episode.audit()
        assert audit["truth_complete"] is False and audit["tools_stowed"] == 1 and audit["truth_completion"] == 0.25
        assert audit["tools"][in_pocket]["stowed"]
        contradicts = audit["contradicts"]
        assert len(contradicts) == 3 and not any(c.startswith(in_pocket) for c in contradicts)
        assert all(": believed stowed, but " in c and "mm from its pocket pose (at most 10)" in c for c in contradicts)
    finally:
        world.close()
