"""The D415 depth-noise model (thesis Eq. 9–11) and the noise it draws on rendered views."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.perception.camera import D415, Camera, look_at
from joinery.perception.noise import MAX_INCIDENCE, add_noise, sigma_mm
from joinery.perception.primitives import box, ellipsoid
from joinery.perception.render import Scene, render

F = 640 / math.tan(math.radians(32.5))
"""Eq. 10: f = 0.5 · 1280 px / tan(65°/2) ≈ 1004.6 px."""

GREY = np.array([[0.7, 0.7, 0.7]])


def test_focal_length_of_eq_10() -> None:
    assert F == pytest.approx(1004.6, abs=0.05)
    assert D415.fx == pytest.approx(F)


def test_eq_9_plane_rms_at_half_a_metre() -> None:
    expected = 0.08 * 500.0 ** 2 / (55.0 * F)   # 0.362 mm
    assert expected == pytest.approx(0.362, abs=0.001)
    assert sigma_mm(np.array(500.0), np.array(0.0), F) == pytest.approx(expected, rel=1e-12)


def test_eq_9_grows_with_depth_squared_and_falls_with_focal_length() -> None:
    depth = np.array([250.0, 500.0, 1000.0])
    sigma = sigma_mm(depth, np.zeros(3), F)
    np.testing.assert_allclose(sigma[1:] / sigma[:-1], 4.0)
    np.testing.assert_allclose(sigma_mm(depth, np.zeros(3), F / 2), 2 * sigma)


def test_eq_11_incidence_term_at_45_degrees() -> None:
    # θ / (π/2 − θ)² at θ = π/4: (π/4) / (π/4)² = 4/π mm, alone when the depth term vanishes.
    assert sigma_mm(np.array(0.0), np.array(math.pi / 4), F) == pytest.approx(4 / math.pi, rel=1e-12)


def test_combined_sigma_is_root_sum_of_squares() -> None:
    rms = 0.08 * 500.0 ** 2 / (55.0 * F)
    angular = (math.pi / 4) / (math.pi / 4) ** 2
    combined = math.sqrt(rms ** 2 + angular ** 2)
    assert sigma_mm(np.array(500.0), np.array(math.pi / 4), F) == pytest.approx(combined, rel=1e-12)
    theta = math.radians(60)
    assert sigma_mm(np.array(800.0), np.array(theta), F) == pytest.approx(
        math.hypot(0.08 * 800 ** 2 / (55 * F), theta / (math.pi / 2 - theta) ** 2), rel=1e-12)


def test_incidence_term_saturates_at_the_return_limit() -> None:
    at_limit = sigma_mm(np.array(500.0), np.array(MAX_INCIDENCE), F)
    assert MAX_INCIDENCE == pytest.approx(math.radians(80))
    assert sigma_mm(np.array(500.0), np.array(math.radians(89.9)), F) == at_limit
    angles = np.radians(np.arange(0, 81, 5.0))
    assert (np.diff(sigma_mm(np.full(len(angles), 500.0), angles, F)) > 0).all()


@pytest.fixture(scope="module")
def frontal_view():
    """A large plane 0.5 m in front of a camera looking straight down, central 160 px of the D415
    at full focal length (every ray within 6.5° of the normal)."""
    slab = box((1.0, 1.0, 0.02), (0.0, 0.0, -0.01))
    scene = Scene(slab, np.eye(4), GREY, table=False)
    intrinsics = D415.cropped(640 - 80, 360 - 80, 160, 160)
    assert intrinsics.fx == pytest.approx(F)
    camera = Camera(intrinsics, look_at(np.array([0.0, 0.0, 0.5]), np.zeros(3), np.array([0.0, 1.0, 0.0])))
    return render(scene, camera)


def test_rendered_frontal_plane_is_exact(frontal_view) -> None:
    assert frontal_view.mask.all()
    np.testing.assert_allclose(frontal_view.depth, 0.5, atol=1e-6)
    assert frontal_view.incidence.max() < math.radians(6.5)


def test_noise_on_frontal_plane_has_eq_9_spread(frontal_view) -> None:
    noisy = add_noise(frontal_view, np.random.default_rng(7))
    error_mm = (noisy.depth.astype(float) - frontal_view.depth) * 1000.0
    expected = 0.08 * 500.0 ** 2 / (55.0 * F)
    assert (noisy.depth > 0).all()
    assert np.std(error_mm) == pytest.approx(expected, rel=0.1)
    assert abs(np.mean(error_mm)) < 0.02   # unbiased: 25 600 samples, standard error 0.002 mm
    # Independent per pixel: neighbouring errors are uncorrelated.
    assert abs(np.corrcoef(error_mm[:, 1:].ravel(), error_mm[:, :-1].ravel())[0, 1]) < 0.03
    np.testing.assert_array_equal(noisy.mask, frontal_view.mask)


def test_noise_is_deterministic_per_seed(frontal_view) -> None:
    first = add_noise(frontal_view, np.random.default_rng(11))
    again = add_noise(frontal_view, np.random.default_rng(11))
    other = add_noise(frontal_view, np.random.default_rng(12))
    np.testing.assert_array_equal(first.depth, again.depth)
    assert not np.array_equal(first.depth, other.depth)


@pytest.fixture(scope="module")
def sphere_view():
    """A sphere seen from above: its silhouette holds every incidence up to grazing."""
    sphere = ellipsoid((0.05, 0.05, 0.05), (0.0, 0.0, 0.0), segments=64)
    scene = Scene(sphere, np.eye(4), GREY, table=False)
    camera = Camera(D415.cropped(640 - 120, 360 - 120, 240, 120),
                    look_at(np.array([0.0, 0.0, 0.6]), np.zeros(3), np.array([0.0, 1.0, 0.0])))
    return render(scene, camera)


def test_no_return_beyond_80_degrees(sphere_view) -> None:
    hit = sphere_view.depth > 0
    grazing = hit & (sphere_view.incidence > MAX_INCIDENCE)
    assert grazing.sum() > 20, "the test needs pixels beyond the incidence limit"
    noisy = add_noise(sphere_view, np.random.default_rng(0))
    assert (noisy.depth[grazing] == 0).all()
    assert (noisy.depth[hit & ~grazing] > 0).all()
    assert (noisy.depth[~hit] == 0).all()
    assert noisy.depth.dtype == np.float32


def test_noise_scales_with_incidence(sphere_view) -> None:
    """Standardised by Eq. 9–11 at the true incidence, the error is unit normal everywhere."""
    keep = (sphere_view.depth > 0) & (sphere_view.incidence <= MAX_INCIDENCE)
    noisy = add_noise(sphere_view, np.random.default_rng(5))
    sigma = sigma_mm(sphere_view.depth * 1000.0, sphere_view.incidence, sphere_view.camera.intrinsics.fx)
    z = (noisy.depth[keep].astype(float) - sphere_view.depth[keep]) * 1000.0 / sigma[keep]
    assert np.std(z) == pytest.approx(1.0, rel=0.1)
    steep = keep & (sphere_view.incidence > math.radians(60))
    flat = keep & (sphere_view.incidence < math.radians(20))
    error = np.abs(noisy.depth.astype(float) - sphere_view.depth)
    assert np.median(error[steep]) > 5 * np.median(error[flat])
