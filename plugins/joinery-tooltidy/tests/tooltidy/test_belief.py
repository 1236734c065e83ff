"""The belief: what the planner is shown of it, forgetting the workbench, done tools, and a
tool's perception moved rigidly to where it was seen again."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from joinery.perception.frames import KeypointFrame
from joinery.perception.psdf import SurfaceCloud
from joinery.perception.scan import PerceivedObject


def _tool(tooltidy, name: str, x: float, y: float, yaw: float):
    belief, scene = tooltidy.perception.belief, tooltidy.scene
    points = np.array([[x + 0.05, y, 0.01], [x - 0.05, y, 0.01], [x, y + 0.01, 0.02]])
    frame = np.eye(4)
    frame[:3, 3] = points[0]
    seen = PerceivedObject(name.rsplit("_", 1)[0], SurfaceCloud(points, np.tile([0.0, 0.0, 1.0], (3, 1)),
                                                                np.full(3, 0.001)),
                           ("a", "b"), points[:2].copy(), ((0, 1),), ("handle",),
                           (KeypointFrame(0, 0, frame, 0.1),), ((0, 1), (0, 1)), ())
    return belief.PerceivedTool(name, name.rsplit("_", 1)[0], 0.99, False, scene.Placement(x, y, yaw), None, 0.001,
                                seen, points)


def test_the_planner_sees_perceived_and_done_tools_and_nothing_before_a_look(tooltidy):
    b = tooltidy.perception.belief.Belief()
    assert b.observation() is None
    b.perceived([_tool(tooltidy, "hammer_1", 0.4, -0.3, 0.0), _tool(tooltidy, "cup_1", 0.5, -0.2, 1.0)])
    b.finish("cup_1", tooltidy.perception.belief.STOWED)
    seen = {t.name: t.done for t in b.observation().tools}
    assert seen == {"hammer_1": None, "cup_1": "stowed"}
    assert b.next_name("cup", set()) == "cup_2" and b.next_name("hammer", {"hammer_1"}) == "hammer_2"
    b.forget_workbench("dropped")
    assert b.observation() is None and b.done == {"cup_1": "stowed"}
    b.perceived([])
    assert [t.name for t in b.observation().tools] == ["cup_1"]  # a done tool stays known


def test_a_tool_seen_again_is_moved_rigidly_with_its_surface_keypoints_and_frames(tooltidy):
    tool = _tool(tooltidy, "hammer_1", 0.4, -0.3, 0.2)
    moved = tooltidy.perception.belief.relocated(tool, tooltidy.scene.Placement(0.45, 0.25, 0.2 + math.pi / 2), 0.01)
    world = tooltidy.cell.world
    move = world.planar(moved.placement, 0.01) @ world.planar(tool.placement).inverse()
    assert np.allclose(moved.perceived.cloud.points, move.transform(tool.perceived.cloud.points))
    assert np.allclose(moved.perceived.keypoints, move.transform(tool.perceived.keypoints))
    assert np.allclose(moved.perceived.frames[0].pose, move.matrix() @ tool.perceived.frames[0].pose)
    assert np.allclose(moved.perceived.cloud.normals, [0.0, 0.0, 1.0])  # turned about z: normals up still
    distances = np.linalg.norm(tool.points[:, None] - tool.points[None], axis=2)
    assert np.allclose(np.linalg.norm(moved.points[:, None] - moved.points[None], axis=2), distances)


def test_each_pocket_keeps_the_lowest_top_its_tool_was_perceived_with(tooltidy):
    b = tooltidy.perception.belief.Belief()
    flat = replace(_tool(tooltidy, "brush_1", 0.4, -0.3, 0.0), pocket="pocket_brush_1")
    b.perceived([flat])
    assert b.lying == {"pocket_brush_1": tooltidy.perception.belief.top(flat.points)}
    assert 0.01 < b.lying["pocket_brush_1"] < 0.02
    on_its_side = replace(flat, points=flat.points + np.array([0.0, 0.0, 0.03]))
    b.forget_workbench("dropped")
    b.perceived([on_its_side])
    assert b.lying["pocket_brush_1"] == tooltidy.perception.belief.top(flat.points)  # still its height lying flat
