"""Turning over a tool that lies on its side (``turning``): which way it fell, from its profiles
(pure), and the turn-over a stow pick-up makes in the cell (headless pybullet, the tool perceived
for real from the wrist camera's views), fallen either way: the tool is let go turned back
near flat. How it lands from there is physics (the bench counts the runs it serves)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.perception import identification
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, drive

from .test_sensing import cell, put_arm


def _roll(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _on_its_side(tilt: float) -> bool:
    """Neither flat nor upside down."""
    return math.radians(20) < tilt < math.radians(160)


def _tool(tooltidy, points: np.ndarray, yaw: float = 0.0):
    """A perceived tool of ``points`` (world) at the origin turned ``yaw`` (no perception behind it)."""
    placement = tooltidy.scene.Placement(0.0, 0.0, yaw)
    return tooltidy.perception.belief.PerceivedTool("brush_1", "brush", 1.0, False, placement, "pocket_brush_1", 0.0,
                                                    None, points)


def test_which_way_a_tool_fell_is_told_by_its_profile_across_it_against_its_height_lying_flat(tooltidy):
    # a handle rising from x = -0.1 to a head at +0.1, 2 cm wide, lying flat
    x, y = np.meshgrid(np.linspace(-0.1, 0.1, 41), np.linspace(-0.01, 0.01, 5))
    flat = np.stack([x.ravel(), y.ravel(), 0.005 + 0.15 * (x.ravel() + 0.1)], axis=1)
    belief = tooltidy.perception.belief.Belief()
    belief.perceived([_tool(tooltidy, flat)])
    flat_profile = belief.lowest["pocket_brush_1"].profile(2)
    assert flat_profile[10] < flat_profile[29]  # rising towards the head
    turning = tooltidy.skills.turning
    for angle, way in ((math.radians(73), 1.0), (math.radians(-73), -1.0), (math.radians(40), 1.0)):
        fallen = flat @ _roll(angle).T
        assert turning.fell(belief, _tool(tooltidy, fallen)) == way
        # registered end to end (its yaw half a turn off): the same fall about the reversed axis
        assert turning.fell(belief, _tool(tooltidy, fallen, math.pi)) == -way
    assert turning.fell(belief, _tool(tooltidy, flat)) == 0.0  # lying flat: nothing across it
    assert turning.standing_higher(belief, _tool(tooltidy, flat + [0.0, 0.0, 0.011])) == pytest.approx(0.011)


def test_turned_turns_the_gripper_about_the_tools_long_axis_at_the_height_given(tooltidy):
    down = Pose.from_axes(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), np.array([0.5, -0.2, 0.03]))
    turned = tooltidy.skills.turning.turned(down, 0.0, math.pi / 2, 0.12)
    assert np.allclose(turned.position, [0.5, -0.2, 0.12])
    assert np.allclose(turned.axis(2), [0.0, 1.0, 0.0], atol=1e-9) and np.allclose(turned.axis(0), [1.0, 0.0, 0.0])


@pytest.mark.parametrize("seed", [0, 9])
@pytest.mark.parametrize("angle", [math.pi / 2, -math.pi / 2])
def test_a_stow_pick_up_turns_a_brush_found_on_its_side_back_before_letting_it_go(tooltidy, angle, seed):
    world, context = cell(tooltidy, "tidy_4", seed)
    try:
        perceiver = tooltidy.perception.perceiving.Perceiver(world.settings, context.pockets,
                                                             identification.load_or_train(), lambda _: None,
                                                             keypoint_classes=frozenset())
        rng = np.random.default_rng(0)

        def perceive() -> None:
            views = []
            for location in context.model().views:
                put_arm(world, context.location_pose(location))
                views.append(tooltidy.perception.sensing.capture(world, world.wrist_camera(), rng))
            context.belief.perceived(perceiver.workbench(views, context.belief.next_name))

        perceive()  # lying flat, as the layout put it
        flat = world.pose("brush_1")
        world.set_pose("brush_1", Pose.translation_only(*(flat.position + [0.0, 0.0, 0.06])) @ Pose.from_rotation(
            flat.rotation_matrix @ _roll(angle)))
        for _ in range(600):
            world.step()
        tilt = tooltidy.cell.world.tilt_of
        assert _on_its_side(tilt(world.pose("brush_1")))
        perceive()
        turning = tooltidy.skills.turning
        assert turning.standing_higher(context.belief, context.belief.tools["brush_1"]) > turning.ON_ITS_SIDE
        released = []  # the true tilt of the tool as the fingers let it go (the landing is physics)
        let_go = world.release
        world.release = lambda: (released.append(tilt(world.pose("brush_1"))), let_go())[1]
        put_arm(world, context.location_pose(context.model().views[0]))
        outcome = drive(tooltidy.skills.picking.PickUpForF(), context,
                        SkillCall("pick_up_for_f", ("rob", "brush_1", "stow")), world, 60.0)
        assert not outcome.success and outcome.data == {"turned_over": True} and "on its side" in outcome.message
        assert world.held() is None and not context.belief.explored  # to be perceived again
        assert context.belief.turns == {"brush_1": 1}
        # turned back the way it fell: let go within 20 degrees of flat (the wrong way: 150 degrees)
        assert len(released) == 1 and released[0] < math.radians(20), [math.degrees(r) for r in released]
        for _ in range(240):
            world.step()
        perceive()
        assert "brush_1" in context.belief.tools  # it fell on the workbench
    finally:
        world.close()
