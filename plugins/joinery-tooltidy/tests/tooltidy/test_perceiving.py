"""Perception in the loop on the real simulated cell: wrist-camera views (ray cast, D415 noise) of
tools where pybullet has them, through segmentation, identification, fusion, keypoints and the
pose registration; the looking skills driven with the arm placed at the view poses.

The simulation's poses and the views' tool labels serve only to evaluate. The identifier is the
stored default model (held-out accuracy is the point); the keypoint networks are tiny ones
trained in seconds (their accuracy is not).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception import identification
from joinery.perception.keypoints.training import load_or_train
from joinery.perception.objects import make_instance
from joinery.perception.segmentation import match_segments
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, drive
from tests.perception.helpers import TINY

from .test_sensing import cell, put_arm
from .test_settings import _read, _section

HELD_OUT_SCENES = (("mixed_5", 1, 1), ("tidy_4", 3, 5))
"""(task, instance set, seed): scenes of held-out instances the accuracy is measured on."""


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """The default identifier and tiny keypoint networks (trained once per class, under a temporary directory)."""
    directory = tmp_path_factory.mktemp("keypoints")
    return identification.load_or_train(), cache(lambda c: load_or_train(c, TINY, 0, directory))


def _perceiver(tooltidy, models, world, context):
    identifier, keypoints = models
    return tooltidy.perception.perceiving.Perceiver(world.settings, context.pockets, identifier, keypoints)


def _views(tooltidy, world, context, rng):
    views = []
    for location in context.model().views:
        put_arm(world, context.location_pose(location))
        views.append(tooltidy.perception.sensing.capture(world, world.wrist_camera(), rng))
    return views


def _errors(tooltidy, world, name, placement) -> tuple[float, float]:
    truth = world.pose(name)
    yaw = abs(math.remainder(tooltidy.cell.world.yaw_of(truth) - placement.yaw, 2 * math.pi))
    return math.hypot(truth.position[0] - placement.x, truth.position[1] - placement.y), yaw


def test_segments_of_a_two_tool_scene_match_the_tools(tooltidy, models):
    settings = _read(tooltidy, _section("tidy_4"), "tidy_4.yaml")
    scene = tooltidy.scene.layout(settings, 0)
    keep = [i for i, t in enumerate(scene.tools) if t.object_class in ("hammer", "spoon")]
    two = replace(scene, tools=tuple(scene.tools[i] for i in keep), poses=tuple(scene.poses[i] for i in keep),
                  pockets=tuple(scene.pockets[i] for i in keep))
    world, context = cell(tooltidy, scene=two)
    try:
        views = _views(tooltidy, world, context, np.random.default_rng(0))
        segmented = _perceiver(tooltidy, models, world, context).segment(views)
        cloud = segmented.cloud
        label = np.stack([view.part.reshape(-1) for view in views])[cloud.view, cloud.pixel]
        segments = segmented.segmentation.segments
        assert len(segments) == 2
        matches = match_segments(segments, [np.flatnonzero(label == k) for k in range(2)])
        # measured: precision 0.960 (hammer) and 0.881 (spoon): table pixels at their silhouettes, averaged
        # up by the measurement with the tool's depth; recall 0.989 and 0.995
        for match in matches:
            assert match.segment is not None
            assert match.precision > 0.85 and match.recall > 0.95, match
    finally:
        world.close()


def test_held_out_tools_are_identified_and_placed(tooltidy, models):
    right, total, position, yaws = 0, 0, [], []
    for task, instance_set, seed in HELD_OUT_SCENES:
        world, context = cell(tooltidy, task, seed, instance_set=instance_set)
        try:
            views = _views(tooltidy, world, context, np.random.default_rng(seed))
            tools = _perceiver(tooltidy, models, world, context).workbench(views, context.belief.next_name)
            assert len(tools) == len(world.tools), task
            for tool in tools:
                truth = min(world.tools, key=lambda n: _errors(tooltidy, world, n, tool.placement)[0])
                total += 1
                right += world.tools[truth].object_class == tool.object_class
                d, a = _errors(tooltidy, world, truth, tool.placement)
                assert tool.pocket == world.pockets[truth].name or tool.object_class != world.tools[truth].object_class
                if tool.object_class != "cup":  # a cup's yaw hangs on its handle alone
                    position.append(d)
                    yaws.append(a)
                assert len(tool.perceived.cloud) > 500 and len(tool.perceived.keypoints) == len(
                    tool.perceived.keypoint_names), tool.name
        finally:
            world.close()
    assert right / total >= 0.95, (right, total)
    assert max(position) < 0.005 and max(yaws) < math.radians(3), (position, yaws)


def test_a_look_into_a_pocket_tells_stowed_from_not(tooltidy, models):
    world, context = cell(tooltidy)
    try:
        perceiver = _perceiver(tooltidy, models, world, context)
        rng = np.random.default_rng(2)
        for name in ("hammer_1", "spoon_1"):
            pocket = world.pockets[name]
            # the tool's top lying on the workbench (its mesh there: a perception would measure the same)
            vertices = make_instance(world.tools[name].object_class, world.tools[name].instance).mesh.vertices
            height = float(world.pose(name).transform(vertices)[:, 2].max())
            put_arm(world, context.location_pose(f"above_{pocket.name}"))
            empty = perceiver.in_pocket([tooltidy.perception.sensing.capture(world, world.wrist_camera(), rng)], pocket)
            assert empty.placement is None
            world.set_pose(name, world.pocket_pose(name))
            for _ in range(30):
                world.step()
            assert world.stowed(name)
            look = tooltidy.skills.looking.look_into_pocket(context, pocket, height, lambda _: perceiver)
            assert look.horizontal < 0.004 and look.yaw < math.radians(2) and look.standing < 0.004, look
            world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.02, 0.0, 0.008])))
            for _ in range(60):
                world.step()
            assert not world.stowed(name)
            off = tooltidy.skills.looking.look_into_pocket(context, pocket, height, lambda _: perceiver)
            assert off.horizontal > 0.015, off
            # propped: one end lifted 25 degrees (held there, as a wall would)
            c, s = math.cos(0.44), math.sin(0.44)
            propped = world.pocket_pose(name).shifted(np.array([0.0, 0.0, 0.02])) @ Pose.from_rotation(
                np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]))
            world.set_pose(name, propped)
            up = tooltidy.skills.looking.look_into_pocket(context, pocket, height, lambda _: perceiver)
            assert up.standing > 0.010, up
            world.set_pose(name, world.pocket_pose(name))
    finally:
        world.close()


def _knock_out(world, name: str) -> None:
    """Drop ``name`` onto the board beside its pocket (half over the walls and the next pocket), settled."""
    world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.0, 0.045, 0.03])))
    for _ in range(240):
        world.step()
    assert not world.stowed(name)


def test_a_look_over_the_board_finds_a_tool_out_of_its_pocket_and_not_the_stowed_ones(tooltidy, models):
    world, context = cell(tooltidy)
    try:
        perceiver = _perceiver(tooltidy, models, world, context)
        world.set_pose("hammer_1", world.pocket_pose("hammer_1"))
        _knock_out(world, "spoon_1")
        views = []
        for position in tooltidy.planning.model.view_positions(world.settings.board):
            put_arm(world, tooltidy.skills.context.looking_down(position.position))
            views.append(tooltidy.perception.sensing.capture(world, world.wrist_camera(), np.random.default_rng(3)))
        hammer_pocket = world.pockets["hammer_1"].name
        away = ["hammer", "screwdriver", "brush"]  # stowed, and the two on the workbench
        [found] = perceiver.on_board(views, [hammer_pocket], context.belief.next_name, set(), away)
        assert found.object_class == "spoon" and found.pocket == world.pockets["spoon_1"].name
        d, yaw = _errors(tooltidy, world, "spoon_1", found.placement)
        assert d < 0.01 and yaw < math.radians(8), (d, math.degrees(yaw))
        board = tooltidy.cell.board
        assert board.FLOOR <= found.base <= board.FLOOR + board.DEPTH
        # the stowed hammer's pocket not left out: it is seen too, where it rests in its pocket
        both = perceiver.on_board(views, [], context.belief.next_name, set(), ["screwdriver", "brush"])
        assert sorted(t.object_class for t in both) == ["hammer", "spoon"]
        hammer = next(t for t in both if t.object_class == "hammer")
        assert _errors(tooltidy, world, "hammer_1", hammer.placement)[0] < 0.005
        assert abs(hammer.base - board.FLOOR) < 0.004
    finally:
        world.close()


def test_no_view_or_nothing_to_see_is_refused(tooltidy, models):
    world, context = cell(tooltidy)
    try:
        perceiver = _perceiver(tooltidy, models, world, context)
        with pytest.raises(PerceptionError, match="no view"):
            perceiver.workbench([], context.belief.next_name)
        put_arm(world, context.location_pose("view_1"))
        view = tooltidy.perception.sensing.capture(world, world.wrist_camera(), np.random.default_rng(0))
        with pytest.raises(PerceptionError, match="no depth"):
            perceiver.workbench([replace(view, depth=np.zeros_like(view.depth))], context.belief.next_name)
        put_arm(world, context.location_pose("above_board"))
        board = tooltidy.perception.sensing.capture(world, world.wrist_camera(), np.random.default_rng(0))
        with pytest.raises(PerceptionError, match="over the workbench"):
            perceiver.workbench([board], context.belief.next_name)
        with pytest.raises(PerceptionError, match="no view"):
            perceiver.in_pocket([], world.pockets["hammer_1"])
    finally:
        world.close()


def test_look_f_perceives_the_workbench_and_identify_f_renames_a_misidentified_tool(tooltidy, models):
    world, context = cell(tooltidy)
    looking = tooltidy.skills.looking
    try:
        perceiver = _perceiver(tooltidy, models, world, context)
        look = looking.LookF(perceiver=lambda _: perceiver)
        outcomes = []
        for location in context.model().views:
            put_arm(world, context.location_pose(location))
            outcomes.append(drive(look, context, SkillCall("look_f", ("rob", location)), world, 10.0))
        assert all(o.success for o in outcomes), outcomes
        belief = context.belief
        assert belief.explored and belief.view_names == list(context.model().views)
        assert sorted(belief.tools) == sorted(world.tools)
        assert all(name in outcomes[-1].message for name in world.tools)
        # the first look took the hammer for a cup: the second look from above it renames it
        hammer = belief.tools.pop("hammer_1")
        belief.tools["cup_1"] = replace(hammer, name="cup_1", object_class="cup", probability=0.5, uncertain=True)
        put_arm(world, context.location_pose("above_cup_1"))
        identify = looking.IdentifyF(perceiver=lambda _: perceiver)
        outcome = drive(identify, context, SkillCall("identify_f", ("rob", "cup_1")), world, 10.0)
        assert outcome.success and outcome.data["renamed"] == {"cup_1": "hammer_1"}, outcome
        assert "cup_1" not in belief.tools and belief.tools["hammer_1"].object_class == "hammer"
        assert not belief.tools["hammer_1"].uncertain
        # a tool out of its pocket, the others stowed as the belief has them: the look over the board finds it
        for name in world.tools:
            world.set_pose(name, world.pocket_pose(name))
            belief.finish(name, tooltidy.perception.belief.STOWED)
        _knock_out(world, "screwdriver_1")
        belief.reopen("screwdriver_1")
        belief.forget_workbench("test")
        for location in context.model().views:
            put_arm(world, context.location_pose(location))
            last = drive(look, context, SkillCall("look_f", ("rob", location)), world, 30.0)
        assert last.success and last.data["on_board"] == ["screwdriver_1"] and not last.data["tools"], last
        assert not last.data["stowed"] and sorted(belief.tools) == ["screwdriver_1"]  # looked into its pocket: out
        last_view = context.model().views[-1]
        assert belief.at == last_view and np.linalg.norm(
            world.gripper_pose().position - context.location_pose(last_view).position) < 0.005
        # every tool in its pocket, none believed done: the board shows them, each looked into its pocket: stowed
        world.set_pose("screwdriver_1", world.pocket_pose("screwdriver_1"))
        belief.done.clear()
        belief.finished.clear()
        belief.forget_workbench("test")
        for location in context.model().views:
            put_arm(world, context.location_pose(location))
            last = drive(look, context, SkillCall("look_f", ("rob", location)), world, 60.0)
        assert last.success and sorted(last.data["stowed"]) == sorted(world.tools), last
        assert sorted(belief.done) == sorted(world.tools) and not belief.tools
        # the hammer back on the workbench, the screwdriver gone from the table: the board look finds
        # nothing, and the arm is back at its view all the same
        world.set_pose("hammer_1", world.workbench_pose("hammer_1").shifted(np.array([0.0, 0.0, 0.002])))
        world.set_pose("screwdriver_1", Pose.translation_only(0.0, -1.5, 0.05))
        for name in ("hammer_1", "screwdriver_1"):
            belief.reopen(name)
        belief.forget_workbench("test")
        for location in context.model().views:
            put_arm(world, context.location_pose(location))
            last = drive(look, context, SkillCall("look_f", ("rob", location)), world, 30.0)
        assert last.success and last.data["tools"] == ["hammer_1"] and not last.data["on_board"], last
        assert belief.at == last_view and np.linalg.norm(
            world.gripper_pose().position - context.location_pose(last_view).position) < 0.005
    finally:
        world.close()
