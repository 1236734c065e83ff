"""stow_f and hand_over_f in the simulated cell (headless pybullet): a tool grasped from the
workbench (the true pose gives the grasp in hand, no pick-up skill) is stowed in its pocket,
judged by the wrist camera's look into it, or handed to the person, who takes it by the handle."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from joinery.perception.objects import make_instance
from joinery.se3 import Pose
from joinery.skills import arm
from joinery.skills.api import SkillCall, drive
from joinery.skills.sim.panda import ARM

from .test_belief import _tool
from .test_settings import _read, _section

DOWN = np.array([0.0, 0.0, -1.0])
HANDLE_X = -0.08
"""Along a hammer's handle (object frame, m): a grasp there leaves no 6 cm of it free."""
GRASPS = {  # the gripper in the tool's object frame: from above, at mid-height
    "hammer_1": Pose.from_axes(np.array([1.0, 0.0, 0.0]), DOWN, np.array([-0.06, 0.0, 0.012])),  # the handle
    "screwdriver_1": Pose.from_axes(np.array([1.0, 0.0, 0.0]), DOWN, np.array([-0.08, 0.0, 0.016])),  # the handle
    "cup_1": Pose.from_axes(np.array([0.0, 1.0, 0.0]), DOWN, np.array([-0.0515, 0.0, 0.08])),  # the rim wall
}


@pytest.fixture
def context(tooltidy, default_models):
    world = tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("mixed_5")), seed=0)
    yield tooltidy.skills.context.TidyContext(world, tooltidy.perception.belief.Belief(), world.scene.pockets,
                                              np.random.default_rng(0))
    world.close()


@pytest.fixture
def true_look(tooltidy, monkeypatch):
    """The look into a pocket reports the true pose (the wrist camera's look from the approach
    height misjudges a long tool: a stowed hammer seen 39 mm off, 14 s of wall time)."""

    def look_into_pocket(context, pocket, height=None, perceiver=None):
        error = context.world.stow_error(pocket.tool)
        return tooltidy.perception.perceiving.PocketLook(tooltidy.scene.Placement(0.0, 0.0, 0.0), error.offset,
                                                         error.yaw, 0)

    monkeypatch.setattr(tooltidy.skills.looking, "look_into_pocket", look_into_pocket)


def _run(context, steps):
    """Drive an arm helper to its end, stepping the world."""
    try:
        while True:
            next(steps)
            context.world.step()
    except StopIteration as stop:
        return stop.value


def _grasp(tooltidy, context, name: str, grasp: Pose, purpose: str) -> None:
    """Gripper teleported 6 cm above the grasp, lowered, fingers closed (attached once both touch),
    lifted 15 cm; the grasp in hand from the true pose."""
    world = context.world
    target = world.pose(name) @ grasp
    q = world.panda.ik_checked(target.shifted(np.array([0.0, 0.0, 0.06])))
    world.physics.reset_joints("panda", ARM, q)
    world.panda.command(q)
    _run(context, arm.open_fingers(context, 0.08))
    assert _run(context, arm.line_move(context, target, arm.insert_limits(context))).reached
    _run(context, arm.close_fingers(context, attach=lambda: context.world.grasp(name)))
    assert world.held() == name
    in_tool = world.pose(name).inverse() @ world.gripper_pose()
    context.belief.held = tooltidy.perception.belief.HeldGrasp(name, purpose, context.grasp_task(purpose), in_tool)
    up = arm.commanded_pose(context).shifted(np.array([0.0, 0.0, 0.15]))
    assert _run(context, arm.line_move(context, up, arm.free_limits(context))).reached


def _to(context, location: str) -> None:
    assert _run(context, arm.move_to(context, context.location_pose(location))).reached


def _stow(tooltidy, context, name: str):
    """Move to in_Q, then stow: the outcome and the stow's simulated seconds."""
    pocket = context.world.pockets[name].name
    _to(context, f"in_{pocket}")
    started = context.world.time
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", name, pocket)), context.world,
                    10.0)
    return outcome, context.world.time - started


@pytest.mark.parametrize("name", ["hammer_1", "screwdriver_1", "cup_1"])
def test_a_held_tool_is_stowed_in_its_pocket(tooltidy, context, true_look, name):
    world = context.world
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    outcome, seconds = _stow(tooltidy, context, name)
    assert outcome.success, outcome.message
    error = world.stow_error(name)
    assert error.offset <= 0.010 and error.yaw <= math.radians(10) and world.stowed(name)
    assert world.held() is None and context.belief.held is None
    assert context.belief.done == {name: tooltidy.perception.belief.STOWED}
    assert outcome.data["touched_board"] is False and outcome.data["tilt"] < math.radians(2)
    assert outcome.data["horizontal"] <= 0.010
    assert seconds < 4.0  # open, settle 0.5 s, back out, up above the pocket to look in


def test_a_tool_released_20_mm_off_its_pocket_is_not_stowed(tooltidy, context):  # the wrist camera's look
    name = "hammer_1"
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    held = context.belief.held
    # the grasp in hand believed 20 mm off along the tool: the hand brings it 20 mm beside its pocket
    off = Pose.translation_only(0.02, 0.0, 0.0) @ held.gripper_in_tool
    context.belief.held = tooltidy.perception.belief.HeldGrasp(name, held.purpose, held.task, off)
    outcome, _ = _stow(tooltidy, context, name)
    assert not outcome.success
    assert outcome.message.startswith(f"{name} is not stowed in pocket_{name}")
    assert outcome.data["horizontal"] > 0.010 and not context.world.stowed(name)
    assert context.belief.done == {} and context.belief.held is None  # let go, not done


def test_a_stow_that_starts_beside_its_release_pose_moves_there_first(tooltidy, context, true_look):
    name = "cup_1"
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    pocket = context.world.pockets[name].name
    beside = context.location_pose(f"above_{pocket}").shifted(np.array([0.03, -0.02, 0.0]))
    assert _run(context, arm.line_move(context, beside, arm.free_limits(context))).reached
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", name, pocket)), context.world,
                    10.0)
    assert outcome.success, outcome.message
    assert context.world.stowed(name) and context.belief.done == {name: tooltidy.perception.belief.STOWED}


def test_a_tool_held_up_by_its_pocket_over_its_release_pose_is_let_go_there(tooltidy, context, true_look):
    """The grasp in hand believed 20 mm lower on the tool than it is: the tool meets the pocket floor
    before the believed frame reaches its release pose; right over the pocket, it is let go there."""
    name = "hammer_1"
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    held = context.belief.held
    off = Pose.translation_only(0.0, 0.0, -0.02) @ held.gripper_in_tool
    context.belief.held = tooltidy.perception.belief.HeldGrasp(name, held.purpose, held.task, off)
    pocket = context.world.pockets[name].name
    _to(context, f"approach_{pocket}")
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", name, pocket)), context.world,
                    10.0)
    assert outcome.success, outcome.message
    assert context.world.held() is None and context.world.stowed(name)


def test_a_tool_held_far_off_its_release_pose_is_put_back_and_its_grasp_rejected(tooltidy, context):
    """The grasp in hand believed 50 mm lower on the tool than it is: the pocket floor holds the tool
    off its release pose by more than ``BLOCKED``; it is put back where it lay, to be grasped another way."""
    name = "hammer_1"
    world = context.world
    lying = world.pose(name)
    context.belief.tools[name] = replace(_tool(tooltidy, name, float(lying.position[0]), float(lying.position[1]),
                                               tooltidy.cell.world.yaw_of(lying)), pocket=f"pocket_{name}")
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    held = context.belief.held
    believed = Pose.translation_only(0.0, 0.0, -0.05) @ held.gripper_in_tool
    context.belief.held = tooltidy.perception.belief.HeldGrasp(name, held.purpose, held.task, believed)
    pocket = world.pockets[name].name
    _to(context, f"approach_{pocket}")
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", name, pocket)), world, 20.0)
    assert not outcome.success and outcome.message.endswith("to be grasped another way"), outcome.message
    assert world.held() is None and context.belief.held is None and not context.belief.done
    assert context.belief.rejected == {(name, "stow"): [believed]}
    assert np.hypot(*(world.pose(name).position[:2] - lying.position[:2])) < 0.02  # back where it lay


def test_stow_refuses_without_the_tool_in_hand(tooltidy, context):
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", "cup_1", "pocket_cup_1")),
                    context.world, 1.0)
    assert not outcome.success and outcome.message == "cannot stow cup_1: holding nothing (the fingers are empty)"


def test_a_hammer_held_by_its_head_is_handed_over_by_its_handle(tooltidy, context):
    world, name = context.world, "hammer_1"
    head = make_instance("hammer", world.tools[name].instance).keypoint("head_centre")
    _grasp(tooltidy, context, name, Pose.from_axes(np.array([0.0, 1.0, 0.0]), DOWN, np.array([head[0], 0.0, 0.013])),
           "handover")
    _to(context, "handover")
    outcome = drive(tooltidy.skills.placing.HandOverF(), context, SkillCall("hand_over_f", ("rob", name)), world, 10.0)
    assert outcome.success, outcome.message
    assert outcome.data["handle_fraction"] >= 0.8
    assert world.person_holds() is None and world.held() is None  # the person put it away, hand open again
    assert world.handed_over == {name: outcome.data["handle_fraction"]}
    assert np.linalg.norm(world.pose(name).position[:2] - np.array(tooltidy.cell.world.PUT_AWAY[:2])) < 0.05
    assert context.belief.done == {name: tooltidy.perception.belief.HANDED} and context.belief.held is None


def test_a_screwdriver_held_by_its_handle_is_not_handed_over(tooltidy, context):
    """Not perceived where it was picked up (the belief has no such tool): it stays in hand."""
    world, name = context.world, "screwdriver_1"
    _grasp(tooltidy, context, name, GRASPS[name], "handover")
    _to(context, "handover")
    outcome = drive(tooltidy.skills.placing.HandOverF(), context, SkillCall("hand_over_f", ("rob", name)), world, 10.0)
    assert not outcome.success
    assert outcome.message == (f"cannot hand over {name}: the handle is covered by the robot's fingers; kept in hand: "
                               "where it was picked up is not known")
    assert world.held() == name and world.person_holds() is None and context.belief.held.tool == name


def test_a_tool_whose_handle_the_fingers_cover_is_put_back_to_be_grasped_another_way(tooltidy, context):
    world, name = context.world, "hammer_1"
    lying = world.pose(name)
    place = tooltidy.scene.Placement(float(lying.position[0]), float(lying.position[1]),
                                     tooltidy.cell.world.yaw_of(lying))
    context.belief.tools[name] = replace(_tool(tooltidy, name, place.x, place.y, place.yaw), pocket=f"pocket_{name}")
    _grasp(tooltidy, context, name, Pose.from_axes(np.array([0.0, 1.0, 0.0]), DOWN, np.array([HANDLE_X, 0.0, 0.013])),
           "handover")
    grasp = context.belief.held.gripper_in_tool
    _to(context, "handover")
    outcome = drive(tooltidy.skills.placing.HandOverF(), context, SkillCall("hand_over_f", ("rob", name)), world, 20.0)
    assert not outcome.success and outcome.message.endswith("put back where it was picked up, to be grasped another "
                                                            "way"), outcome.message
    assert world.held() is None and context.belief.held is None and world.handed_over == {}
    assert context.belief.rejected == {(name, "handover"): [grasp]}
    now = world.pose(name)
    assert np.hypot(*(now.position[:2] - lying.position[:2])) < 0.01  # back where it lay
    assert abs(math.remainder(tooltidy.cell.world.yaw_of(now) - place.yaw, 2 * math.pi)) < math.radians(5)


def test_a_stowed_neighbour_knocked_out_of_its_pocket_is_taken_back_from_the_done_tools(tooltidy, context, true_look):
    world, belief = context.world, context.belief
    pockets = {p.tool: p for p in context.pockets}
    here = pockets["hammer_1"]
    name = min((n for n in pockets if n != "hammer_1"),
               key=lambda n: np.hypot(pockets[n].rest.x - here.rest.x, pockets[n].rest.y - here.rest.y))
    rest = pockets[name].rest
    assert np.hypot(rest.x - here.rest.x, rest.y - here.rest.y) <= tooltidy.skills.placing.NEIGHBOURS
    world.set_pose(name, world.pocket_pose(name))
    for _ in range(30):
        world.step()
    belief.finished[name] = replace(_tool(tooltidy, name, rest.x, rest.y, rest.yaw), pocket=pockets[name].name)
    belief.done[name] = tooltidy.perception.belief.STOWED
    assert _run(context, tooltidy.skills.placing._check_stowed(context, here, everywhere=False)) == []  # still stowed
    assert belief.done == {name: tooltidy.perception.belief.STOWED}
    world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.0, 0.03, 0.01])))  # knocked half out
    for _ in range(60):
        world.step()
    assert not world.stowed(name)
    assert _run(context, tooltidy.skills.placing._check_stowed(context, here, everywhere=False)) == [name]
    assert belief.done == {} and name in belief.tools and name not in belief.finished
    assert belief.at == f"above_{here.name}"  # back over the pocket it stowed into, where the plan has it


def test_the_tasks_last_stow_looks_into_every_stowed_pocket(tooltidy, context, true_look):
    world, belief = context.world, context.belief
    pockets = {p.tool: p for p in context.pockets}
    here = pockets["hammer_1"]

    def apart(n: str) -> float:
        return float(np.hypot(pockets[n].rest.x - here.rest.x, pockets[n].rest.y - here.rest.y))

    name = max((n for n in pockets if n != "hammer_1"), key=apart)
    assert apart(name) > tooltidy.skills.placing.NEIGHBOURS  # no neighbour's look goes there
    world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.0, 0.03, 0.01])))  # half out of it
    for _ in range(60):
        world.step()
    assert not world.stowed(name)
    rest = pockets[name].rest
    belief.finished[name] = replace(_tool(tooltidy, name, rest.x, rest.y, rest.yaw), pocket=pockets[name].name)
    belief.done[name] = tooltidy.perception.belief.STOWED
    assert _run(context, tooltidy.skills.placing._check_stowed(context, here, everywhere=False)) == []
    assert belief.done == {name: tooltidy.perception.belief.STOWED}  # believed stowed still
    last_look = tooltidy.skills.placing._check_stowed(context, here, everywhere=True)
    assert _run(context, last_look) == [name]  # the last look
    assert belief.done == {} and name in belief.tools


def test_the_last_stow_is_the_one_that_leaves_no_stow_to_do(tooltidy, context):
    belief = context.belief
    for name in ("spoon_1", "brush_1"):  # mixed_5 stows a spoon, a brush and a cup
        belief.finished[name] = replace(_tool(tooltidy, name, 0.3, 0.2, 0.0), pocket=f"pocket_{name}")
        belief.done[name] = tooltidy.perception.belief.STOWED
    assert not tooltidy.skills.placing._every_stow_done(context)
    belief.finished["cup_1"] = replace(_tool(tooltidy, "cup_1", 0.3, 0.2, 0.0), pocket="pocket_cup_1")
    belief.done["cup_1"] = tooltidy.perception.belief.STOWED
    assert tooltidy.skills.placing._every_stow_done(context)


def test_a_stow_that_starts_tilted_levels_the_tool_first(tooltidy, context, true_look):
    name = "cup_1"
    world = context.world
    _grasp(tooltidy, context, name, GRASPS[name], "stow")
    pocket = world.pockets[name]
    turn = math.radians(6.5)  # about the tool's own x, at its release pose: there, but tilted
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(turn), -math.sin(turn)], [0.0, math.sin(turn), math.cos(turn)]])
    tilted = context.tool_target(pocket, 0.0) @ Pose.from_rotation(tilt, np.zeros(3))
    _to(context, f"approach_{pocket.name}")
    _run(context, arm.joint_move(context, tilted @ context.belief.held.gripper_in_tool))
    believed = world.gripper_pose() @ context.belief.held.gripper_in_tool.inverse()
    assert np.linalg.norm(believed.position - tilted.position) <= tooltidy.skills.placing.AT_POCKET
    # was refused: "tilted in hand", again and again
    assert tooltidy.cell.world.tilt_of(believed) > tooltidy.skills.placing.LEVEL
    outcome = drive(tooltidy.skills.placing.StowF(), context, SkillCall("stow_f", ("rob", name, pocket.name)), world,
                    10.0)
    assert outcome.success, outcome.message
    assert world.stowed(name) and context.belief.done == {name: tooltidy.perception.belief.STOWED}
