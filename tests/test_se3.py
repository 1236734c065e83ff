"""Rigid transforms: quaternions of half turns, where sign-copying conversions go wrong."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from joinery.se3 import Pose


@pytest.mark.parametrize("axis", [(1, -1, 0), (0, 1, -1), (0, 0, 1), (1, 2, 3)])
def test_the_quaternion_of_a_half_turn_rotates_like_the_pose(axis):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    half_turn = 2 * np.outer(axis, axis) - np.eye(3)
    pose = Pose(tuple(half_turn.ravel()), (0.1, 0.2, 0.3))
    matrix = np.array(pb.getMatrixFromQuaternion(pose.quaternion_xyzw())).reshape(3, 3)
    assert np.allclose(matrix, half_turn, atol=1e-9)


def test_quaternions_round_trip_and_agree_with_pybullet():
    from scipy.spatial.transform import Rotation

    for rotation in Rotation.random(200, random_state=7):
        matrix = rotation.as_matrix()
        pose = Pose.from_rotation(matrix, (0.1, -0.2, 0.3))
        q = pose.quaternion_xyzw()
        assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        assert np.allclose(np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3), matrix, atol=1e-9)
        back = Pose.from_quaternion(*pose.to_pybullet())
        assert np.allclose(back.matrix(), pose.matrix(), atol=1e-9)


def test_inverse_and_transform_of_points():
    pose = Pose.from_axes(np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.array([1.0, 2.0, 3.0]))
    points = np.array([[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]])
    assert np.allclose(pose.transform(points), [[1.0, 2.1, 3.0], [0.8, 2.0, 3.0]])
    assert np.allclose((pose.inverse() @ pose).matrix(), np.eye(4))
    assert np.allclose(pose.inverse().transform(pose.transform(points)), points)
