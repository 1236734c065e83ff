"""Rigid transforms: quaternions of half turns, where sign-copying conversions go wrong."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from joinery.domains.beams.se3 import Pose


@pytest.mark.parametrize("axis", [(1, -1, 0), (0, 1, -1), (0, 0, 1), (1, 2, 3)])
def test_the_quaternion_of_a_half_turn_rotates_like_the_pose(axis):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    half_turn = 2 * np.outer(axis, axis) - np.eye(3)
    pose = Pose(tuple(half_turn.ravel()), (0.1, 0.2, 0.3))
    matrix = np.array(pb.getMatrixFromQuaternion(pose.quaternion_xyzw())).reshape(3, 3)
    assert np.allclose(matrix, half_turn, atol=1e-9)
