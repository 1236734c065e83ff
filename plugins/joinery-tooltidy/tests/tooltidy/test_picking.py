"""The look-ahead pick-up ``pick_up_for_f`` in the cell (headless pybullet), on tools perceived for
real (``test_grasps.perceived_tool``): lifted and held for either purpose, the grasp in hand in the
belief; an out-of-reach tool and a tool no longer where it was perceived fail cleanly."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from joinery.errors import SkillError
from joinery.se3 import Pose, pose_error
from joinery.skills.api import SkillCall, drive

from .test_grasps import models_directory, tidy_context
from .test_settings import _read, _section


@pytest.fixture
def cell(tooltidy, default_models):  # a pick-up at a tool's pocket looks into it with the default identifier
    world = tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("handover_2")), seed=0)
    yield world
    world.close()


def _pick(tooltidy, context, name: str, purpose: str):
    moved = drive(tooltidy.skills.moving.MoveF(), context, SkillCall("move_f", ("rob", f"at_{name}")), context.world,
                  20.0)
    assert moved.success, moved.message
    return drive(tooltidy.skills.picking.PickUpForF(), context, SkillCall("pick_up_for_f", ("rob", name, purpose)),
                 context.world, 60.0)


@pytest.mark.parametrize("purpose", ["stow", "handover"])
@pytest.mark.parametrize("name", ["screwdriver_1", "hammer_1", "cup_1"])
def test_a_tool_is_picked_up_for_either_purpose(tooltidy, cell, tmp_path_factory, name, purpose):
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    before = cell.pose(name)
    outcome = _pick(tooltidy, context, name, purpose)
    assert outcome.success, outcome.message
    assert cell.held() == name and cell.panda.finger_width() > tooltidy.skills.picking.SHUT
    assert cell.pose(name).position[2] - before.position[2] > 0.8 * context.tidy.lift
    held = context.belief.held
    task = context.grasp_task(purpose)
    assert held is not None and (held.tool, held.purpose, held.task) == (name, purpose, task)
    # the belief's grasp in hand matches the simulation's (the tool was perceived where it lay); a
    # handover grasp leaves the handle free, far from the centre of mass: the tool may pivot in the
    # fingers as it is lifted (the screwdriver by its shaft turns about 33 degrees), so only its position
    d, a = pose_error(held.gripper_in_tool, cell.pose(name).inverse() @ cell.gripper_pose())
    assert d < (0.01 if purpose == "stow" else 0.02) and (a < np.radians(5) or purpose == "handover"), (
        d, np.degrees(a))
    data = outcome.data
    assert data["task"] == task and data["rank"] >= 0 and data["score"] > 0 and 1 <= data["tries"] <= 3
    assert len(data["contacts"]) == 2 and all(len(points) for points in data["contacts"])
    assert 0 < data["planning_seconds"] and 0 < data["seconds"] < 30


def test_a_pick_up_for_a_handover_avoids_a_grasp_rejected_for_covering_the_handle(tooltidy, cell, tmp_path_factory):
    name = "hammer_1"
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    lying = cell.pose(name)
    first = _pick(tooltidy, context, name, "handover")
    assert first.success, first.message
    covered = context.belief.held.gripper_in_tool
    cell.release()
    context.belief.held = None
    cell.set_pose(name, lying)
    context.belief.rejected[(name, "handover")] = [covered]
    again = _pick(tooltidy, context, name, "handover")
    assert again.success, again.message
    # a candidate clear of the rejected grasp is taken first; when every one is near it (with the
    # session's small keypoint networks on an AMD EPYC machine all 8 handover candidates lay within
    # COVERING of it), the farthest (test_candidates_near_a_rejected_grasp_come_last_farthest_first)
    planned = np.linalg.norm(np.array(again.data["planned_in_tool"]) - covered.position)
    if again.data["near_rejected"] < again.data["candidates"]:
        assert planned > tooltidy.skills.picking.COVERING, (planned, again.data)
    moved = np.linalg.norm(context.belief.held.gripper_in_tool.position - covered.position)
    assert moved > tooltidy.skills.picking.COVERING / 2, (moved, again.data)  # another grasp: not the one rejected


def test_a_pick_up_for_a_stow_takes_a_grasp_that_reaches_the_pocket(tooltidy, cell, tmp_path_factory):
    name = "hammer_1"
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    outcome = _pick(tooltidy, context, name, "stow")
    assert outcome.success, outcome.message
    pocket = context.belief.tools[name].pocket
    model = context.model()
    seed = cell.panda.q()
    for location in (model.above(pocket), model.approach(pocket), model.target(pocket)):
        seed = cell.panda.ik_checked(context.location_pose(location, model), seed=seed)


def test_a_pick_up_for_a_stow_into_a_pocket_out_of_reach_tries_no_grasp(tooltidy, cell, tmp_path_factory):
    """The look-ahead: every grasp of the tool reaches it, none can bring it to its (moved) pocket."""
    name = "hammer_1"
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    pocket = context.belief.tools[name].pocket
    far = tooltidy.scene.Placement(1.5, 0.0, 0.0)
    context.pockets = tuple(replace(p, rest=far) if p.name == pocket else p for p in context.pockets)
    outcome = _pick(tooltidy, context, name, "stow")
    assert not outcome.success and "0 tried" in outcome.message, outcome.message
    assert cell.held() is None
    # the failed pick-up forgot the workbench; perceived again, the same tool is picked up for a handover
    again = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    again.pockets = context.pockets
    handover = _pick(tooltidy, again, name, "handover")
    assert handover.success, handover.message


def test_candidates_near_a_rejected_grasp_come_last_farthest_first(tooltidy):
    picking, grasps = tooltidy.skills.picking, tooltidy.skills.grasps
    frame = Pose.translation_only(0.4, -0.2, 0.0)

    def candidate(x: float, rank: int):
        pose = Pose.translation_only(0.4 + x, -0.2, 0.05)
        return grasps.PandaGrasp(pose, pose, 0.02, 0.04, 1.0 - rank / 10, rank, None)

    candidates = [candidate(x, rank) for rank, x in enumerate((0.0, 0.02, 0.10, 0.01, 0.05))]
    order, near = picking._avoiding(candidates, frame, [Pose.translation_only(0.0, 0.0, 0.05)])
    assert near == 3 and [c.rank for c in order] == [2, 4, 1, 3, 0]
    assert picking._avoiding(candidates, frame, []) == (candidates, 0)


def test_a_tool_out_of_reach_fails_cleanly(tooltidy, cell, tmp_path_factory):
    cell.set_pose("hammer_1", cell.pose("hammer_1").shifted(np.array([0.55, 0.0, 0.0])))
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["hammer_1"])
    start = cell.time
    outcome = drive(tooltidy.skills.picking.PickUpForF(), context,
                    SkillCall("pick_up_for_f", ("rob", "hammer_1", "stow")), cell, 30.0)
    assert not outcome.success and "out of reach, 0 tried" in outcome.message, outcome.message
    assert cell.held() is None and context.belief.held is None
    assert cell.time - start < 0.5  # nothing moved: no candidate was reachable


def test_a_tool_moved_after_perception_is_missed_three_times_then_given_up(tooltidy, cell, tmp_path_factory):
    """Every candidate planned on the stale perception misses: three are tried, then the pick-up fails."""
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["screwdriver_1"])
    cell.set_pose("screwdriver_1", cell.pose("screwdriver_1").shifted(np.array([0.0, 0.12, 0.0])))
    outcome = _pick(tooltidy, context, "screwdriver_1", "stow")
    assert not outcome.success and "3 tried" in outcome.message, outcome.message
    assert outcome.message.count("the fingers closed") + outcome.message.count("stopped") == 3
    assert cell.held() is None and context.belief.held is None
    assert not context.belief.explored and not context.belief.tools  # the next plan perceives it again


def test_a_failed_pick_up_at_its_pocket_looks_into_the_pocket_instead_of_forgetting_the_workbench(
        tooltidy, cell, tmp_path_factory):
    """A failed stow's look saw the tool 40 mm beside its pocket; it lies in it: the tries close on
    nothing (or nudge it), then the look into the pocket finds it, stowed or where it now lies."""
    name = "screwdriver_1"
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), [name])
    cell.set_pose(name, cell.pocket_pose(name))
    for _ in range(60):
        cell.step()
    assert cell.stowed(name)
    belief, rest = context.belief, cell.pockets[name].rest
    beside = tooltidy.scene.Placement(rest.x, rest.y + 0.04, rest.yaw)
    belief.tools[name] = tooltidy.perception.belief.relocated(belief.tools[name], beside, tooltidy.cell.board.FLOOR)
    moved = drive(tooltidy.skills.moving.MoveF(), context, SkillCall("move_f", ("rob", "above_board")), cell, 20.0)
    assert moved.success, moved.message
    outcome = drive(tooltidy.skills.picking.PickUpForF(), context, SkillCall("pick_up_for_f", ("rob", name, "stow")),
                    cell, 60.0)
    assert not outcome.success and cell.held() is None
    assert belief.explored and belief.at == f"above_pocket_{name}"  # looked into the pocket, the workbench kept
    if belief.done:
        settled = cell.settled_stow_errors()[name]  # a round handle's contact chatter is no motion
        assert belief.done == {name: tooltidy.perception.belief.STOWED} and settled.stowed, (outcome.message, settled)
    else:  # the tries nudged it out: the belief has it where the look saw it
        seen, truth = belief.tools[name].placement, cell.pose(name).position
        assert np.hypot(seen.x - truth[0], seen.y - truth[1]) < 0.03, (seen, truth)  # propped on a wall: 2 cm


def test_a_tool_not_perceived_is_refused_a_malformed_call_raises(tooltidy, cell, tmp_path_factory):
    context = tidy_context(tooltidy, cell, models_directory(tmp_path_factory), ["hammer_1"])
    skill = tooltidy.skills.picking.PickUpForF()
    outcome = drive(skill, context, SkillCall("pick_up_for_f", ("rob", "cup_1", "stow")), cell, 5.0)
    assert not outcome.success and "cup_1 is not a perceived tool" in outcome.message
    with pytest.raises(SkillError):
        drive(skill, context, SkillCall("pick_up_for_f", ("rob", "hammer_1")), cell, 5.0)
