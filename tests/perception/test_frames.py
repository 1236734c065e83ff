"""Keypoint frames at both ends of every skeleton link (thesis 4.6.3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.frames import KeypointFrame, link_frames
from joinery.perception.objects import make_instance
from tests.perception.helpers import pose_of, rotation_about

HAMMER_LIKE = np.array([[0.0, 0.0, 0.0], [0.25, 0.0, 0.02], [0.25, 0.05, 0.02]])
"""Handle end, head centre, head face: three keypoints not on one line."""

LINKS = ((0, 1), (1, 2))


def _moved(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    return points @ t[:3, :3].T + t[:3, 3]


def _stick_cloud(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Two keypoints and a flat stick cloud along x: 1 cm wide along ``wide``, 2 mm thick."""
    keypoints = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    wide = np.array([0.0, math.cos(0.5), math.sin(0.5)])          # tilted 29° up from +y
    thin = np.cross([1.0, 0.0, 0.0], wide)
    count = 3000
    cloud = (np.outer(rng.uniform(0, 0.2, count), [1, 0, 0]) + np.outer(rng.uniform(-0.005, 0.005, count), wide)
             + np.outer(rng.uniform(-0.001, 0.001, count), thin))
    return keypoints, cloud


def _assert_frame(frame: KeypointFrame, keypoints: np.ndarray, links) -> None:
    pose = frame.pose
    rotation = pose[:3, :3]
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])
    a, b = links[frame.link]
    other = b if frame.keypoint == a else a
    assert frame.keypoint in (a, b)
    np.testing.assert_allclose(pose[:3, 3], keypoints[frame.keypoint])
    along = keypoints[other] - keypoints[frame.keypoint]
    assert frame.length == pytest.approx(np.linalg.norm(along))
    np.testing.assert_allclose(pose[:3, 0], along / np.linalg.norm(along), atol=1e-12)


def test_frames_at_both_ends_of_every_link() -> None:
    frames = link_frames(HAMMER_LIKE, LINKS)
    assert [(f.link, f.keypoint) for f in frames] == [(0, 0), (0, 1), (1, 1), (1, 2)]
    for frame in frames:
        _assert_frame(frame, HAMMER_LIKE, LINKS)
    # The two ends of a link look at each other.
    np.testing.assert_allclose(frames[0].pose[:3, 0], -frames[1].pose[:3, 0], atol=1e-12)


def test_third_keypoint_lies_in_the_xy_plane_on_positive_y() -> None:
    for frame in link_frames(HAMMER_LIKE, LINKS):
        a, b = LINKS[frame.link]
        third = ({0, 1, 2} - {a, b}).pop()
        local = np.linalg.inv(frame.pose) @ np.append(HAMMER_LIKE[third], 1.0)
        assert local[2] == pytest.approx(0.0, abs=1e-12)
        assert local[1] > 0.01


def test_third_keypoint_frame_by_hand() -> None:
    keypoints = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, -0.2, 0.0]])
    first = link_frames(keypoints, [(0, 1)])[0]
    np.testing.assert_allclose(first.pose[:3, :3], [[1, 0, 0], [0, -1, 0], [0, 0, -1]], atol=1e-12)
    assert first.length == pytest.approx(0.1)


def test_two_keypoint_skeleton_uses_the_clouds_principal_axis() -> None:
    keypoints, cloud = _stick_cloud(np.random.default_rng(0))
    wide = np.array([0.0, math.cos(0.5), math.sin(0.5)])
    frames = link_frames(keypoints, [(0, 1)], cloud)
    assert len(frames) == 2
    for frame in frames:
        _assert_frame(frame, keypoints, [(0, 1)])
        y = frame.pose[:3, 1]
        assert abs(y @ wide) > 0.999
        assert y[2] > 0, "y is signed towards world up"


def test_horizontal_cross_axis_is_signed_by_the_clouds_skew() -> None:
    rng = np.random.default_rng(1)
    count = 4000
    # A flat horizontal cloud along x, wide along y and lopsided: most points at +y, a long
    # thin tail at -y (negative third moment along world y).
    across = np.where(rng.random(count) < 0.8, rng.uniform(0.0, 0.004, count), rng.uniform(-0.012, 0.0, count))
    cloud = np.column_stack([rng.uniform(0, 0.2, count), across, np.zeros(count)])
    keypoints = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    frames = link_frames(keypoints, [(0, 1)], cloud)
    ys = [frame.pose[:3, 1] for frame in frames]
    # Signed by the third moment: y points towards the long tail, at both ends of the link.
    for y in ys:
        np.testing.assert_allclose(y, [0, -1, 0], atol=1e-9)
    centred = cloud - cloud.mean(axis=0)
    assert np.sum((centred @ ys[0]) ** 3) > 0


@pytest.mark.parametrize("cloud", [None, np.zeros((2, 3))], ids=["none", "two-points"])
def test_two_keypoint_skeleton_without_cloud_raises(cloud) -> None:
    keypoints = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])
    with pytest.raises(PerceptionError, match="point cloud"):
        link_frames(keypoints, [(0, 1)], cloud)


def test_collinear_third_keypoint_falls_back_to_the_cloud() -> None:
    keypoints, cloud = _stick_cloud(np.random.default_rng(2))
    collinear = np.vstack([keypoints, [[0.1, 0.0, 0.0]]])
    with pytest.raises(PerceptionError):
        link_frames(collinear, [(0, 2), (2, 1)])
    frames = link_frames(collinear, [(0, 2), (2, 1)], cloud)
    wide = np.array([0.0, math.cos(0.5), math.sin(0.5)])
    assert all(abs(f.pose[:3, 1] @ wide) > 0.999 for f in frames)


def test_coincident_keypoints_raise() -> None:
    keypoints = np.array([[0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    with pytest.raises(PerceptionError, match="link 0"):
        link_frames(keypoints, [(0, 1)])


def test_three_keypoint_frames_move_rigidly() -> None:
    t = pose_of(rotation_about([0.3, -1.0, 0.5], 2.1), np.array([0.4, -0.2, 0.7]))
    before = link_frames(HAMMER_LIKE, LINKS)
    after = link_frames(_moved(HAMMER_LIKE, t), LINKS)
    for old, new in zip(before, after, strict=True):
        np.testing.assert_allclose(new.pose, t @ old.pose, atol=1e-12)
        assert new.length == pytest.approx(old.length)


@pytest.mark.parametrize("angle", [0.7, 2.5, -1.9])
def test_two_keypoint_frames_move_rigidly_about_the_vertical(angle: float) -> None:
    """World up orients two-keypoint frames, so rigidity holds for motions that keep it:
    rotations about z and translations (an object moved on the table)."""
    keypoints, cloud = _stick_cloud(np.random.default_rng(3))
    t = pose_of(rotation_about([0, 0, 1], angle), np.array([0.3, 0.1, 0.02]))
    before = link_frames(keypoints, [(0, 1)], cloud)
    after = link_frames(_moved(keypoints, t), [(0, 1)], _moved(cloud, t))
    for old, new in zip(before, after, strict=True):
        np.testing.assert_allclose(new.pose, t @ old.pose, atol=1e-9)


@pytest.mark.parametrize("object_class", ["hammer", "screwdriver"])
def test_frames_of_object_instances_are_rigid(object_class: str) -> None:
    obj = make_instance(object_class, 0)
    rng = np.random.default_rng(4)
    cloud, _, _ = obj.mesh.sample_surface(2000, rng)
    t = pose_of(rotation_about([0, 0, 1], 1.2), np.array([0.5, -0.3, 0.0]))
    before = link_frames(obj.keypoints, obj.links, cloud)
    after = link_frames(_moved(obj.keypoints, t), obj.links, _moved(cloud, t))
    assert len(before) == 2 * len(obj.links)
    for old, new in zip(before, after, strict=True):
        _assert_frame(old, obj.keypoints, obj.links)
        np.testing.assert_allclose(new.pose, t @ old.pose, atol=1e-9)
