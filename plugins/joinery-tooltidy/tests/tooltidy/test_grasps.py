"""The Panda's task-oriented grasps (``grasps``) on tools perceived in the cell (headless pybullet).

The tools are perceived for real, but without segmentation: noisy D415 views of the true
instance's mesh at its true pose (``perception.render.Scene``, ``scan_cameras``/``capture``),
fused by ``reconstruct`` and given keypoints by ``perceive`` with the default keypoint model
of the class when it has been trained (in ``$JOINERY_MODELS``, the session's temporary
directory: a test that trains it), else a small one trained into the session's temporary
directory. ``perceived_tool`` and ``tidy_context``
serve the other Tool Tidy skill tests too.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from joinery.perception.grasping.trial import suits
from joinery.perception.keypoints.model import TrainedModel, TrainSettings, model_path
from joinery.perception.keypoints.training import load_or_train
from joinery.perception.objects import make_instance
from joinery.perception.render import Scene
from joinery.perception.scan import ScanSettings, capture, perceive, reconstruct, scan_cameras
from joinery.skills.sim.panda import ARM, FINGERS

from .test_settings import _read, _section

SMALL = TrainSettings(instances=1, views=8, steps=300, batch=8, lr=3e-3, channels=16, depth=2, input_size=64,
                      heatmap_size=32, sigma=2.0)
"""A keypoint network that trains in seconds, for classes whose default model is not trained yet:
rough keypoints, but apart (a tinier one puts them all at one place, which perception refuses).
At 40 steps, on an AMD EPYC machine, a cup's keypoints came out so rough that synthesis found a
single handover grasp, not from above; at 100, a hammer's gave one handover candidate that closed on
nothing; training's floats differ between processors."""


def keypoint_model(object_class: str, directory: Path) -> TrainedModel:
    """The default model of the class if trained (never trains it), else a ``SMALL`` one in ``directory``."""
    default = model_path(object_class, TrainSettings(), 0)
    if default.is_file():
        return TrainedModel.load(default)
    return load_or_train(object_class, SMALL, directory=directory)


def has_default_model(object_class: str) -> bool:
    return model_path(object_class, TrainSettings(), 0).is_file()


@cache
def _perceived(object_class: str, index: int, pose: tuple[float, ...], directory: Path, seed: int):
    instance = make_instance(object_class, index)
    rng = np.random.default_rng(seed)
    scene = Scene(instance.mesh, np.array(pose).reshape(4, 4), instance.colours)
    low, high = scene.mesh.bounds()
    settings = ScanSettings()
    views = capture(scene, scan_cameras((low + high) / 2, settings, rng), rng)
    return perceive(instance, views, reconstruct(views, settings)[-1], keypoint_model(object_class, directory),
                    settings)


def perceived_tool(tooltidy, world, name: str, directory: Path, seed: int = 0):
    """Tool ``name`` of the world as perceived where it lies now (class known, placement its true
    planar pose, its own pocket), cached per instance and pose."""
    tool, pose = world.tools[name], world.pose(name)
    perceived = _perceived(tool.object_class, tool.instance, tuple(pose.matrix().round(9).ravel()), directory, seed)
    placement = tooltidy.scene.Placement(float(pose.position[0]), float(pose.position[1]),
                                         tooltidy.cell.world.yaw_of(pose))
    return tooltidy.perception.belief.PerceivedTool(name, tool.object_class, 1.0, False, placement, f"pocket_{name}",
                                                    0.0, perceived, perceived.cloud.points)


def models_directory(tmp_path_factory) -> Path:
    """Where this session's small keypoint models go."""
    directory = tmp_path_factory.getbasetemp() / "keypoints"
    directory.mkdir(exist_ok=True)
    return directory


def tidy_context(tooltidy, world, directory: Path, names=None, seed: int = 0):
    """A ``TidyContext`` whose belief holds the world's tools (or ``names``) as perceived now."""
    belief = tooltidy.perception.belief.Belief()
    belief.perceived([perceived_tool(tooltidy, world, n, directory) for n in (names or world.tools)])
    return tooltidy.skills.context.TidyContext(world, belief, world.scene.pockets, np.random.default_rng(seed))


@pytest.fixture
def cell(tooltidy):
    world = tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("handover_2")), seed=0)
    yield world
    world.close()


def test_candidates_come_from_above_best_first_with_their_pregrasp(tooltidy, cell, tmp_path_factory):
    grasps = tooltidy.skills.grasps
    perceived = perceived_tool(tooltidy, cell, "hammer_1", models_directory(tmp_path_factory))
    choice = grasps.panda_grasps(perceived.perceived, "stability", seed=0)
    assert choice.task == "stability" and len(choice.grasps) >= 3 and choice.found >= len(choice.grasps) - 1
    assert choice.grasps[0].rank == 0 and [g.rank for g in choice.grasps] == sorted(g.rank for g in choice.grasps)
    assert [g.score for g in choice.grasps[1:]] == sorted((g.score for g in choice.grasps[1:]), reverse=True)
    for g in choice.grasps:
        assert grasps.from_above(g) and g.pose.axis(2)[2] <= -math.cos(grasps.MAX_TILT) + 1e-9
        np.testing.assert_allclose(g.pose.position - g.approach.position, 0.10 * g.pose.axis(2), atol=1e-9)
        assert 0.0 < g.gap <= g.opening <= 0.08 + 1e-9
        # the grasp target lies between the planned finger contacts, on the closing axis (its y)
        middle = g.grasp.contacts.mean(axis=0)
        local = g.pose.inverse().transform(middle[None])[0]
        assert np.hypot(local[0], local[2]) < 0.02, local
    turned = choice.grasps[0].turned()
    np.testing.assert_allclose(turned.pose.position, choice.grasps[0].pose.position)
    np.testing.assert_allclose(turned.pose.axis(2), choice.grasps[0].pose.axis(2), atol=1e-12)
    np.testing.assert_allclose(turned.pose.axis(1), -choice.grasps[0].pose.axis(1), atol=1e-12)


@pytest.mark.parametrize("name", ["screwdriver_1", "cup_1"])
def test_the_panda_fingers_close_on_the_tool_at_a_planned_grasp(tooltidy, cell, tmp_path_factory, name):
    """The frame conversion checked in the cell: the arm put at the grasp target (kinematically),
    the fingers at the approach gap, closing them grasps the tool where synthesis said."""
    grasps = tooltidy.skills.grasps
    perceived = perceived_tool(tooltidy, cell, name, models_directory(tmp_path_factory))
    choice = grasps.panda_grasps(perceived.perceived, "stability", seed=1)
    panda = cell.panda
    grasp = next(g for c in choice.grasps if (g := grasps.reachable(panda, c)) is not None)
    q = panda.ik_checked(grasp.pose)
    cell.physics.reset_joints("panda", ARM, q)
    cell.physics.reset_joints("panda", FINGERS, [grasp.opening / 2] * 2)
    panda.command(q)
    panda.command_fingers(0.0)
    assert np.linalg.norm(cell.gripper_pose().position - grasp.pose.position) < 1e-3
    for _ in range(240):
        cell.step()
        if cell.grasp(name):
            break
    assert cell.held() == name
    assert abs(panda.finger_width() - grasp.gap) < 0.01  # closing steps of 2 mm, a noisy thin wall
    touched = [np.array([p.position_on_b for p in cell.physics.closest("panda", name, 0.002, link_a=f)])
               for f in FINGERS]
    planned = grasp.grasp.contacts
    sides = []
    for points in touched:  # on the pads (18 x 20 mm) near a planned contact, one finger each side
        assert len(points) and np.min(np.linalg.norm(planned[:, None] - points[None], axis=2)) < 0.02
        sides.append(np.sign(cell.gripper_pose().inverse().transform(points)[:, 1].mean()))
    assert sorted(sides) == [-1.0, 1.0]


def test_a_tool_out_of_reach_has_no_reachable_grasp(tooltidy, cell, tmp_path_factory):
    grasps = tooltidy.skills.grasps
    far = cell.pose("hammer_1").shifted(np.array([0.55, 0.0, 0.0]))  # 1.1 m from the base
    cell.set_pose("hammer_1", far)
    perceived = perceived_tool(tooltidy, cell, "hammer_1", models_directory(tmp_path_factory))
    choice = grasps.panda_grasps(perceived.perceived, "stability", seed=0)
    assert choice.grasps
    assert all(grasps.reachable(cell.panda, g) is None for g in choice.grasps[:4])


def test_a_grasp_is_reachable_only_when_the_poses_it_must_carry_the_tool_to_are(tooltidy, cell, tmp_path_factory):
    """The look-ahead past the pick-up: ``then`` names where the held tool goes next."""
    grasps = tooltidy.skills.grasps
    perceived = perceived_tool(tooltidy, cell, "hammer_1", models_directory(tmp_path_factory))
    choice = grasps.panda_grasps(perceived.perceived, "stability", seed=0)
    grasp = next(g for g in choice.grasps if grasps.reachable(cell.panda, g, 0.1) is not None)
    near = grasps.reachable(cell.panda, grasp, 0.1, lambda pose: [pose.shifted(np.array([0.0, 0.1, 0.2]))])
    assert near is not None
    far = grasps.reachable(cell.panda, grasp, 0.1, lambda pose: [pose.shifted(np.array([0.9, 0.0, 0.0]))])
    assert far is None


@pytest.mark.skipif(not all(has_default_model(c) for c in ("screwdriver", "hammer")),
                    reason="the default keypoint models of the screwdriver and the hammer are not trained yet")
def test_the_handover_grasp_lies_in_the_handover_region_more_often_than_the_baseline(tooltidy, cell,
                                                                                    tmp_path_factory):
    """The look-ahead: the first reachable grasp's planned contacts, judged on the true instance."""
    grasps = tooltidy.skills.grasps
    directory = models_directory(tmp_path_factory)
    inside = {"handover": 0, "baseline": 0}
    for name in ("screwdriver_1", "hammer_1"):
        perceived = perceived_tool(tooltidy, cell, name, directory)
        tool = cell.tools[name]
        instance, pose = make_instance(tool.object_class, tool.instance), cell.pose(name)
        for task in inside:
            for seed in (0, 1, 2):
                choice = grasps.panda_grasps(perceived.perceived, task, seed=seed)
                grasp = next(g for c in choice.grasps if (g := grasps.reachable(cell.panda, c)) is not None)
                contacts = pose.inverse().transform(grasp.grasp.contacts)
                inside[task] += suits(instance, "handover", {str(i): c[None] for i, c in enumerate(contacts)})
    assert inside["handover"] >= 5 and inside["handover"] > inside["baseline"], inside
