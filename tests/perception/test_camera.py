"""Pinhole cameras: projection round trips, rays, resampled intrinsics and look-at poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.perception.camera import D415, Camera, Intrinsics, look_at, orbit

SMALL = Intrinsics(80, 60, 70.0, 72.0, 41.3, 28.9)
"""A small, deliberately non-centred camera with non-square pixels."""


def _random_pose(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = q, rng.uniform(-1, 1, 3)
    return pose


@pytest.fixture
def camera() -> Camera:
    return Camera(SMALL, _random_pose(np.random.default_rng(3)))


def _assert_rotation(pose: np.ndarray) -> None:
    rotation = pose[:3, :3]
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])


def test_d415_focal_length_from_hfov() -> None:
    assert D415.fx == pytest.approx(640 / math.tan(math.radians(32.5)))
    assert D415.fx == pytest.approx(1004.6, abs=0.05)
    assert D415.fy == D415.fx
    assert (D415.cx, D415.cy) == (639.5, 359.5)
    np.testing.assert_allclose(D415.matrix, [[D415.fx, 0, 639.5], [0, D415.fx, 359.5], [0, 0, 1]])


def test_project_inverts_back_project(camera: Camera) -> None:
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.2, 2.0, (SMALL.height, SMALL.width))
    points = camera.back_project(depth)
    uv, z = camera.project(points.reshape(-1, 3))
    v, u = np.mgrid[0:SMALL.height, 0:SMALL.width]
    np.testing.assert_allclose(uv, np.stack([u.ravel(), v.ravel()], axis=1), atol=1e-9)
    np.testing.assert_allclose(z, depth.ravel(), rtol=1e-12)


def test_back_project_of_principal_point_lies_on_optical_axis(camera: Camera) -> None:
    depth = np.zeros((SMALL.height, SMALL.width))
    depth[:] = 1.5
    points = camera.back_project(depth)
    # z-depth, not range: every pixel's point lies on the plane 1.5 m in front of the camera.
    np.testing.assert_allclose((points - camera.centre) @ camera.pose[:3, 2], 1.5, atol=1e-12)


def test_rays_pass_through_projected_points(camera: Camera) -> None:
    rng = np.random.default_rng(1)
    local = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(0.3, 3.0, 50)])
    points = local @ camera.pose[:3, :3].T + camera.pose[:3, 3]
    uv, z = camera.project(points)
    np.testing.assert_allclose(z, local[:, 2], atol=1e-12)
    origins, directions = camera.rays(uv)
    np.testing.assert_allclose(origins, np.broadcast_to(camera.centre, origins.shape))
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
    offset = points - origins
    along = np.einsum("ij,ij->i", offset, directions)
    assert (along > 0).all()
    np.testing.assert_allclose(along, np.linalg.norm(offset, axis=1), rtol=1e-10)


@pytest.mark.parametrize("factor", [0.25, 0.5, 2.0])
def test_scaled_intrinsics_keep_projection(factor: float) -> None:
    rng = np.random.default_rng(2)
    full = Camera(D415, orbit(np.zeros(3), 0.6, 30, 50))
    small = full.with_intrinsics(D415.scaled(factor))
    assert small.intrinsics.width == round(1280 * factor)
    assert small.intrinsics.height == round(720 * factor)
    points = rng.uniform(-0.1, 0.1, (100, 3))
    uv, z = full.project(points)
    uv_small, z_small = small.project(points)
    # Pixel centres: pixel u spans [u - 0.5, u + 0.5], so edges scale, centres shift by half a pixel.
    np.testing.assert_allclose(uv_small, (uv + 0.5) * factor - 0.5, atol=1e-9)
    np.testing.assert_allclose(z_small, z)


def test_scaled_image_corners_map_to_corners() -> None:
    half = D415.scaled(0.5)
    full = Camera(D415, np.eye(4))
    half_camera = full.with_intrinsics(half)
    # The outer edge of the full image (u = -0.5) is the outer edge of the half image.
    _, directions = full.rays(np.array([[-0.5, -0.5], [1279.5, 719.5]]))
    uv, _ = half_camera.project(directions)
    np.testing.assert_allclose(uv, [[-0.5, -0.5], [639.5, 359.5]], atol=1e-9)


@pytest.mark.parametrize("window", [(100.0, 50.0, 400.0, 200), (600.5, 300.0, 64.0, 64), (0.0, 0.0, 720.0, 90)])
def test_cropped_intrinsics_project_to_crop_pixel(window: tuple[float, float, float, int]) -> None:
    left, top, side, size = window
    rng = np.random.default_rng(4)
    full = Camera(D415, orbit(np.zeros(3), 0.6, 120, 40))
    crop = full.with_intrinsics(D415.cropped(left, top, side, size))
    assert (crop.intrinsics.width, crop.intrinsics.height) == (size, size)
    points = rng.uniform(-0.1, 0.1, (100, 3))
    uv, _ = full.project(points)
    uv_crop, _ = crop.project(points)
    s = size / side
    np.testing.assert_allclose(uv_crop, (uv - [left, top] + 0.5) * s - 0.5, atol=1e-9)


def test_crop_of_window_centre_is_crop_centre() -> None:
    full = Camera(D415, np.eye(4))
    crop = full.with_intrinsics(D415.cropped(200.0, 100.0, 300.0, 150))
    _, directions = full.rays(np.array([[200 - 0.5 + 150, 100 - 0.5 + 150]]))
    uv, _ = crop.project(directions)
    np.testing.assert_allclose(uv, [[74.5, 74.5]], atol=1e-9)


@pytest.mark.parametrize("eye", [(1.0, 0.5, 0.8), (-0.3, 0.2, 0.1), (0.0, -2.0, 0.0), (0.1, 0.0, -0.5)])
def test_look_at_is_orthonormal_and_centres_target(eye: tuple[float, float, float]) -> None:
    target = np.array([0.05, -0.02, 0.03])
    pose = look_at(np.array(eye), target)
    _assert_rotation(pose)
    np.testing.assert_allclose(pose[:3, 3], eye)
    forward = (target - eye) / np.linalg.norm(target - eye)
    np.testing.assert_allclose(pose[:3, 2], forward, atol=1e-12)
    camera = Camera(SMALL, pose)
    uv, z = camera.project(target[None])
    np.testing.assert_allclose(uv[0], [SMALL.cx, SMALL.cy], atol=1e-9)
    assert z[0] == pytest.approx(np.linalg.norm(target - eye))
    # Image-up is towards world up: a point above the target appears higher (smaller v).
    above, _ = camera.project((target + [0, 0, 0.01])[None])
    assert above[0, 1] < SMALL.cy
    # x right, y down: the image x axis is horizontal.
    assert pose[2, 0] == pytest.approx(0.0, abs=1e-12)


def test_look_at_straight_down_is_still_a_rotation() -> None:
    pose = look_at(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    _assert_rotation(pose)
    np.testing.assert_allclose(pose[:3, 2], [0, 0, -1], atol=1e-12)


@pytest.mark.parametrize(("azimuth", "elevation"), [(0, 0), (90, 30), (200, 60), (315, -20), (45, 89)])
def test_orbit_places_camera_on_sphere_looking_at_target(azimuth: float, elevation: float) -> None:
    target = np.array([0.1, 0.2, 0.05])
    pose = orbit(target, 0.5, azimuth, elevation)
    _assert_rotation(pose)
    offset = pose[:3, 3] - target
    assert np.linalg.norm(offset) == pytest.approx(0.5)
    assert offset[2] == pytest.approx(0.5 * math.sin(math.radians(elevation)))
    assert math.degrees(math.atan2(offset[1], offset[0])) % 360 == pytest.approx(azimuth % 360)
    np.testing.assert_allclose(pose[:3, 2], -offset / 0.5, atol=1e-12)
