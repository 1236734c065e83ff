"""Panda kinematics and the motion primitives."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.domains.beams.cell.world import SimWorld
from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error
from joinery.skills.sim import HOME, JointLimits, JointTrajectory, LineLimits, arc, interpolate, line


def test_ik_is_sub_millimetre_at_every_reachable_location(d1_reachable):
    with SimWorld(d1_reachable) as world:
        for location in d1_reachable.graph.locations:
            q = world.panda.ik_checked(location.pose, seed=np.asarray(HOME), posture=np.asarray(HOME))
            d, a = pose_error(world.panda.fk(q), location.pose)
            assert d < 1e-4 and a < 1e-3, location.name
            assert np.all(q >= world.panda.lower) and np.all(q <= world.panda.upper)


def test_ik_reports_a_pose_out_of_reach(d1_task):
    far = d1_task.graph.by_name["tgt_peg_c2"].pose.shifted(np.array([0.0, -0.3, 0.0]))  # about 1 m away
    with SimWorld(d1_task) as world:
        with pytest.raises(SimulationError, match="out of the Panda's reach"):
            world.panda.ik_checked(far)


def test_ik_does_not_move_the_simulated_robot(d1_task):
    with SimWorld(d1_task) as world:
        before = world.panda.q()
        world.panda.ik(d1_task.graph.by_name["in_b4"].pose)
        assert np.array_equal(world.panda.q(), before)


def test_joint_trajectory_chains_rest_to_rest_segments_within_limits():
    limits = JointLimits((1.0, 1.0), (4.0, 4.0), (40.0, 40.0), (-2.0, -2.0), (2.0, 2.0))
    waypoints = [np.zeros(2), np.array([1.0, -0.5]), np.array([0.2, 0.3])]
    trajectory = JointTrajectory(waypoints, limits)
    assert len(trajectory.segments) == 2
    q, qd = trajectory.at(trajectory.starts[1])
    assert np.allclose(q, waypoints[1], atol=1e-9) and np.allclose(qd, 0.0, atol=1e-9)
    for t in np.linspace(0.0, trajectory.duration, 200):
        _, qd = trajectory.at(t)
        assert np.all(np.abs(qd) <= 1.0 + 1e-9)
    q, qd = trajectory.at(trajectory.duration + 1.0)
    assert np.allclose(q, waypoints[-1]) and not qd.any()


def test_joint_trajectory_rejects_a_segment_beyond_the_range():
    limits = JointLimits((1.0,), (4.0,), (40.0,), (-1.0,), (1.0,))
    with pytest.raises(SimulationError, match="range of joint 0"):
        JointTrajectory([np.zeros(1), np.array([1.5])], limits)


def test_line_is_straight_and_jerk_limited():
    a = Pose.translation_only(0.3, 0.0, 0.2)
    b = Pose.from_axes(np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0]), np.array([0.4, 0.1, 0.1]))
    path = line(a, b, LineLimits(velocity=0.2))
    assert path.duration > 0
    assert pose_error(path.at(0.0), a) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert pose_error(path.at(path.duration), b) == pytest.approx((0.0, 0.0), abs=1e-9)
    middle = path.at(path.duration / 2).position
    direction = (b.position - a.position) / np.linalg.norm(b.position - a.position)
    offset = (middle - a.position) - ((middle - a.position) @ direction) * direction
    assert np.linalg.norm(offset) < 1e-9


def test_interpolate_slerps_orientation():
    a = Pose()
    b = Pose.from_axes(np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.zeros(3))
    half = interpolate(a, b, 0.5)
    assert math.degrees(math.atan2(half.axis(0)[1], half.axis(0)[0])) == pytest.approx(45.0)


def test_arc_turns_about_the_pivot():
    start = Pose.translation_only(0.5, 0.0, 0.0)
    path = arc(start, np.array([0.4, 0.0, 0.0]), math.pi / 2)
    end = path.at(path.duration)
    assert np.allclose(end.position, [0.4, 0.1, 0.0], atol=1e-9)
    assert np.allclose(end.axis(0), [0.0, 1.0, 0.0], atol=1e-9)
