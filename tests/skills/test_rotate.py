"""assemble_f_rotate on D2: b6 enters the angle joint b7j2 square and is turned to its angle."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.skills.context import SkillContext
from tests.conftest import DATA

from .conftest import RAMP_BEAMS, execute, execute_all


@pytest.fixture
def d2() -> SkillContext:
    task = BeamTask.load(DATA / "d2.xml", RAMP_BEAMS)
    context = SkillContext.create(task)
    yield context
    context.world.close()


def test_rotate_turns_b6_about_its_hole_onto_its_target(d2):
    world = d2.world
    assert "b6" in d2.task.needs_rotation
    # Put b6 where assemble_f_square leaves it (its square prerotate pose) and take hold of it there.
    world.set_pose("b6", d2.object_pose_at("b6", "prerot_b6"))
    execute_all(d2, [("move_f", "above_assembly_area"), ("move_f", "prerot_b6"), ("pick_up_f", "b6l1")])
    outcome = execute(d2, "assemble_f_rotate", "b6j1")
    assert outcome.success, outcome.message
    assert outcome.data["location"] == "tgt_b6" and outcome.data["seated"]
    d, a = d2.pose_error("b6")
    assert d <= 0.002 and a <= np.radians(2)
