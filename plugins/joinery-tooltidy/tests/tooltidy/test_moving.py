"""``move_f`` in the cell (headless pybullet): the empty hand reaches home, the views and the
tools' hover and pregrasp poses; a held tool is carried level to its pocket on lines, vertical
between the pocket's locations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.errors import SkillError
from joinery.se3 import pose_error
from joinery.skills.api import SkillCall, drive

from .test_grasps import models_directory, tidy_context
from .test_settings import _read, _section


@pytest.fixture
def cell(tooltidy):
    world = tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("handover_2")), seed=0)
    yield world
    world.close()


def _move(tooltidy, context, location: str):
    return drive(tooltidy.skills.moving.MoveF(), context, SkillCall("move_f", ("rob", location)), context.world, 20.0)


def _tilt(pose) -> float:
    return math.acos(float(np.clip(pose.axis(2)[2], -1.0, 1.0)))


def test_the_empty_hand_reaches_home_the_views_and_above_every_tool(tooltidy, cell, tmp_path_factory):
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["screwdriver_1", "hammer_1"])
    for location in ("home", "view_1", "view_2", "view_3", "above_hammer_1", "at_hammer_1", "above_hammer_1",
                     "view_1", "above_screwdriver_1", "at_screwdriver_1", "above_screwdriver_1", "home"):
        outcome = _move(tooltidy, context, location)
        assert outcome.success, outcome.message
        goal = context.location_pose(location)
        d, a = pose_error(cell.gripper_pose(), goal)
        assert d <= context.settings.reach_tolerance and a <= context.settings.angle_tolerance, location
        assert cell.gripper_pose().axis(2)[2] < -0.999  # pointing down
        assert outcome.data["seconds"] > 0
    assert cell.held() is None
    assert not any(cell.physics.contacts("panda", name) for name in cell.tools)


def test_a_held_tool_is_carried_level_to_its_pocket(tooltidy, cell, tmp_path_factory):
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["hammer_1"])
    assert _move(tooltidy, context, "at_hammer_1").success
    picked = drive(tooltidy.skills.picking.PickUpForF(), context,
                   SkillCall("pick_up_for_f", ("rob", "hammer_1", "stow")), cell, 60.0)
    assert picked.success, picked.message
    tilt = _tilt(cell.pose("hammer_1"))
    pocket = context.pocket("pocket_hammer_1")
    tilts: list[float] = []
    watched = _Watch(tooltidy.skills.moving.MoveF(), lambda: tilts.append(_tilt(cell.pose("hammer_1"))))
    for location in ("above_hammer_1", "above_board", "above_pocket_hammer_1", "approach_pocket_hammer_1",
                     "in_pocket_hammer_1"):
        start = cell.gripper_pose().position
        tilts.clear()
        outcome = drive(watched, context, SkillCall("move_f", ("rob", location)), cell, 20.0)
        assert outcome.success, outcome.message
        assert cell.held() == "hammer_1"
        assert max(abs(t - tilt) for t in tilts) < math.radians(1.5), location  # level all the way
        if location.startswith(("approach_", "in_")):  # a vertical line down
            np.testing.assert_allclose(cell.gripper_pose().position[:2], start[:2], atol=1e-3)
    target = context.tool_target(pocket, 0.0)
    assert np.hypot(*(cell.pose("hammer_1").position - target.position)[:2]) < 0.005
    assert abs(tooltidy.skills.context.yaw_difference(tooltidy.cell.world.yaw_of(cell.pose("hammer_1")),
                                                      tooltidy.cell.world.yaw_of(target))) < math.radians(2)


def test_an_unknown_location_or_a_malformed_call_raises(tooltidy, cell, tmp_path_factory):
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["hammer_1"])
    with pytest.raises(SkillError, match="no fine location nowhere"):
        _move(tooltidy, context, "nowhere")
    with pytest.raises(SkillError, match="expected arguments"):
        drive(tooltidy.skills.moving.MoveF(), context, SkillCall("move_f", ("rob",)), cell, 1.0)


class _Watch:
    """A skill run that calls ``watch()`` after every control period of ``skill``."""

    def __init__(self, skill, watch):
        self.skill, self.watch, self.name = skill, watch, skill.name

    def run(self, context, call):
        run = self.skill.run(context, call)
        try:
            while True:
                next(run)
                yield
                self.watch()
        except StopIteration as stop:
            return stop.value
