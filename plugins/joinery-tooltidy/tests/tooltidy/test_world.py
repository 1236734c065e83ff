"""The simulated Tool Tidy cell (headless pybullet): tools at rest where the layout put them,
the stowed rule, determinism, the person's hand and the Panda's reach."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.perception.objects import make_instance
from joinery.se3 import Pose

from .test_settings import _read, _section


@pytest.fixture(params=[("tidy_4", 0), ("tidy_4", 7), ("mixed_5", 0), ("mixed_5", 3)], ids=lambda p: f"{p[0]}-{p[1]}")
def cell(request, tooltidy):
    name, seed = request.param
    world = tooltidy.cell.world.TidyWorld(_read(tooltidy, _section(name), f"{name}.yaml"), seed=seed)
    yield world
    world.close()


def _yaw_error(world_module, a: Pose, b: Pose) -> float:
    return abs((world_module.yaw_of(a) - world_module.yaw_of(b) + math.pi) % (2 * math.pi) - math.pi)


def test_tools_rest_where_the_layout_put_them_and_do_not_drift(tooltidy, cell):
    w = tooltidy.cell.world
    assert set(cell.tools) == {t.name for t in cell.scene.tools}
    settled = cell.poses()
    for name, pose in settled.items():
        laid = cell.workbench_pose(name)
        assert np.hypot(*(pose.position - laid.position)[:2]) < 0.003, name
        assert abs(pose.position[2] - laid.position[2]) < 0.008, name  # a lying screwdriver pitches ~3°
        assert _yaw_error(w, pose, laid) < math.radians(2), name
    for _ in range(round(5.0 / cell.dt)):
        cell.step()
    assert cell.time == pytest.approx(5.0)
    for name, pose in cell.poses().items():
        assert np.linalg.norm(pose.position - settled[name].position) < 0.001, name
        assert _yaw_error(w, pose, settled[name]) < math.radians(0.5), name
        assert not cell.stowed(name)


def test_a_tool_in_its_pocket_is_stowed_one_beside_it_is_not(tooltidy, cell):
    for name in cell.tools:
        pocket = cell.pocket_pose(name)
        cell.set_pose(name, pocket.shifted(np.array([0.0, 0.0, 0.001])))
        for _ in range(60):
            cell.step()
        error = cell.stow_error(name)
        assert error.stowed, (name, error)
        assert cell.stowed(name)
        # beside the pocket: 15 mm off along x
        cell.set_pose(name, pocket.shifted(np.array([0.015, 0.0, 0.001])))
        assert not cell.stowed(name)
        turned = pocket @ Pose.from_rotation(np.array([[math.cos(0.3), -math.sin(0.3), 0],
                                                       [math.sin(0.3), math.cos(0.3), 0], [0, 0, 1]]))
        cell.set_pose(name, turned)
        assert not cell.stowed(name)  # 17° off in yaw
        cell.set_pose(name, cell.workbench_pose(name).shifted(np.array([0.0, 0.0, 0.002])))


def test_the_stowed_rule_is_position_yaw_and_rest_not_tilt(tooltidy):
    error = tooltidy.cell.world.StowError
    assert error(0.009, math.radians(9), 0.001, 0.01).stowed
    assert not error(0.011, 0.0, 0.0, 0.0).stowed  # propped on a wall or beside the pocket
    assert not error(0.0, math.radians(11), 0.0, 0.0).stowed
    assert not error(0.0, 0.0, 0.01, 0.0).stowed and not error(0.0, 0.0, 0.0, 0.1).stowed  # still moving
    assert error(0.0, 0.0, 0.0, 0.0, standing=0.009).stowed and not error(0.0, 0.0, 0.0, 0.0, standing=0.011).stowed


def test_a_tool_lying_upside_down_in_its_pocket_is_stowed_by_its_centre(tooltidy, cell):
    name = "screwdriver_1"
    vertices = make_instance(cell.tools[name].object_class, cell.tools[name].instance).mesh.vertices
    centre = Pose.translation_only(*((vertices.min(axis=0) + vertices.max(axis=0)) / 2))
    upside_down = cell.pocket_pose(name) @ centre @ Pose.from_rotation(np.diag([1.0, -1.0, -1.0])) @ centre.inverse()
    cell.set_pose(name, upside_down.shifted(np.array([0.0, 0.0, 0.002])))
    for _ in range(120):
        cell.step()
    error = cell.stow_error(name)
    height = float(np.ptp(vertices[:, 2]))
    assert error.stowed and error.offset < 0.004 and error.tilt > math.radians(170), error
    assert abs(error.origin - height) < 0.004, (error.origin, height)  # its frame's origin stands its height up
    assert abs(error.standing) < 0.003, error
    cell.set_pose(name, cell.workbench_pose(name).shifted(np.array([0.0, 0.0, 0.002])))


def test_a_brush_on_its_side_stands_higher_and_propped_up_more_is_not_stowed(tooltidy, cell):
    name = "brush_1"
    vertices = make_instance(cell.tools[name].object_class, cell.tools[name].instance).mesh.vertices
    centre = Pose.translation_only(*((vertices.min(axis=0) + vertices.max(axis=0)) / 2))
    on_its_side = cell.pocket_pose(name) @ centre @ Pose.from_rotation(
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])) @ centre.inverse()
    cell.set_pose(name, on_its_side)
    side = cell.stow_error(name)
    higher = float(np.ptp(vertices[:, 1]) - np.ptp(vertices[:, 2])) / 2  # its width stands where its height did
    assert side.standing == pytest.approx(higher, abs=1e-6) and side.offset < 1e-6, side
    cell.set_pose(name, on_its_side.shifted(np.array([0.0, 0.0, tooltidy.cell.stowing.STOW_STANDING - higher + 0.002])))
    assert not cell.stowed(name)  # propped up: its top stands too high
    cell.set_pose(name, cell.workbench_pose(name).shifted(np.array([0.0, 0.0, 0.002])))


def test_a_rolled_handle_that_chatters_in_its_pocket_has_settled_a_sliding_tool_has_not(tooltidy):
    with tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("tidy_4"), "tidy_4.yaml"), seed=0) as world:
        name = "screwdriver_1"
        c, s = math.cos(0.6), math.sin(0.6)  # this roll leaves its contacts chattering (spin ~0.1 rad/s)
        world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.0, 0.0, 0.005])) @ Pose.from_rotation(
            np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])))
        for _ in range(120):
            world.step()
        error = world.settled_stow_errors()[name]
        assert error.stowed and error.speed < 0.001 and error.spin < 0.01, error
        world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.0, 0.0, 0.05])))  # falling in
        assert not world.settled_stow_errors(0.1)[name].stowed


def test_same_seed_twice_same_poses_after_stepping(tooltidy):
    settings = _read(tooltidy, _section("mixed_5"))
    runs = []
    for _ in range(2):
        with tooltidy.cell.world.TidyWorld(settings, seed=5) as world:
            name = sorted(world.tools)[0]
            world.set_pose(name, world.pocket_pose(name).shifted(np.array([0.004, -0.003, 0.03])))
            for _ in range(240):
                world.step()
            runs.append({n: p.matrix() for n, p in world.poses().items()})
    assert runs[0].keys() == runs[1].keys()
    for name in runs[0]:
        np.testing.assert_array_equal(runs[0][name], runs[1][name])


def test_the_person_closes_on_a_presented_tool_and_holds_it(tooltidy):
    person = tooltidy.cell.person
    with tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("tidy_4")), seed=0) as world:
        name = "screwdriver_1"
        hand = world.person.pose()
        extent = world.tools[name].extent
        height = float(np.ptp(world._vertices[name][:, 2]))
        # the tool along the hand's x, its far end between the pads, its middle at the pads' height
        at = hand @ Pose.translation_only(-person.PALM[0] - 0.005 - extent[0] / 2, 0.0, -height / 2)
        world.set_pose(name, at)
        bullet = world.physics.bullet  # the robot presenting it: a stand-in fixed constraint
        com = world.physics.pose(name)
        presenter = bullet.createConstraint(world.physics.uid(name), -1, -1, -1, bullet.JOINT_FIXED, [0, 0, 0],
                                            [0, 0, 0], list(com.translation),
                                            childFrameOrientation=list(com.quaternion_xyzw()))
        assert world.person_holds() is None
        world.person.close()
        for _ in range(240):
            world.step()
            if world.person_holds() is not None:
                break
        hold = world.person_holds()
        assert hold is not None and hold.tool == name
        assert len(hold.points) > 0
        assert hold.centre[0] > world._vertices[name][:, 0].max() - 0.05  # the far end of the tool
        assert world.person.gap() < extent[1] + 0.002
        bullet.removeConstraint(presenter)  # the robot lets go
        before = world.pose(name).position
        for _ in range(480):
            world.step()
        assert np.linalg.norm(world.pose(name).position - before) < 0.003  # held against gravity
        assert world.person.open() == name and world.person_holds() is None
        for _ in range(240):
            world.step()
        assert world.pose(name).position[2] < before[2] - 0.1  # let go, it falls


def test_the_panda_reaches_above_a_tool_without_touching_the_board(tooltidy):
    with tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("mixed_5")), seed=0) as world:
        panda = world.panda
        for name in ("hammer_1", "cup_1"):
            tool = world.pose(name)
            yaw = tooltidy.cell.world.yaw_of(tool)
            above = Pose.from_axes(np.array([math.cos(yaw), math.sin(yaw), 0.0]), np.array([0.0, 0.0, -1.0]),
                                   tool.position + np.array([0.0, 0.0, 0.15]))
            start, goal = panda.q(), panda.ik_checked(above)
            touched = False
            for k in range(1, 481):
                panda.command(start + (goal - start) * min(1.0, k / 360))
                world.step()
                touched = touched or bool(world.physics.contacts("panda", "board"))
            reached = world.gripper_pose()
            assert np.linalg.norm(reached.position - above.position) < 0.005, name
            assert not touched
            assert not world.physics.contacts("panda", name)
            camera = world.wrist_camera_pose()
            assert camera.axis(2)[2] < -0.99  # looking down at the tool
            assert 0.15 < camera.position[2] - tool.position[2] < 0.35
            assert world.wrist_camera().project(tool.position[None])[1][0] > 0  # in front of the camera


def test_the_panda_grasps_a_tool_between_its_fingers(tooltidy):
    with tooltidy.cell.world.TidyWorld(_read(tooltidy, _section("tidy_4")), seed=0) as world:
        name = "screwdriver_1"
        assert not world.grasp(name)  # fingers nowhere near it
        ee = world.gripper_pose()
        world.panda.command_fingers(0.08)
        for _ in range(120):
            world.step()
        height = float(np.ptp(world._vertices[name][:, 2]))
        # the tool's middle between the open fingers (its y along the closing axis), held there by a stand-in
        world.set_pose(name, ee @ Pose.translation_only(0.0, 0.0, -height / 2))
        bullet = world.physics.bullet
        com = world.physics.pose(name)
        presenter = bullet.createConstraint(world.physics.uid(name), -1, -1, -1, bullet.JOINT_FIXED, [0, 0, 0],
                                            [0, 0, 0], list(com.translation),
                                            childFrameOrientation=list(com.quaternion_xyzw()))
        world.panda.command_fingers(0.0)
        grasped = False
        for _ in range(240):
            world.step()
            if world.grasp(name, tolerance=0.001):
                grasped = True
                break
        bullet.removeConstraint(presenter)
        assert grasped and world.held() == name
        before = world.pose(name).position
        for _ in range(240):
            world.step()
        assert np.linalg.norm(world.pose(name).position - before) < 0.005
        assert world.release() == name and world.held() is None
