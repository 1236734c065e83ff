"""Midpoint triangulation of n rays (thesis Eq. 2) and leave-one-out rejection of a wrong view."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.triangulate import midpoint, ray_distances, triangulate

TARGET = np.array([0.03, -0.02, 0.05])


def _centres(count: int, rng: np.random.Generator) -> np.ndarray:
    """Camera centres around and above the target, 0.4–0.6 m away."""
    azimuth = np.linspace(0, 2 * np.pi, count, endpoint=False) + rng.uniform(-0.2, 0.2, count)
    elevation = rng.uniform(0.3, 1.1, count)
    distance = rng.uniform(0.4, 0.6, count)
    return TARGET + distance[:, None] * np.column_stack(
        [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])


def _rays_through(points: np.ndarray, origins: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Directions from the origins through the points, with random (positive) lengths."""
    directions = points - origins
    return directions * rng.uniform(0.5, 3.0, (len(origins), 1))


def _perturb(directions: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """Rotate every direction by ``angle`` radians about a random perpendicular axis."""
    unit = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    axis = np.cross(unit, rng.standard_normal(unit.shape))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return np.cos(angle) * unit + np.sin(angle) * np.cross(axis, unit)


def _least_squares(origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """argmin_P Σ ‖(I − bbᵀ)(P − A)‖², solved from its normal equations by lstsq."""
    b = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    blocks = [np.eye(3) - np.outer(d, d) for d in b]
    design = np.concatenate(blocks)
    rhs = np.concatenate([m @ a for m, a in zip(blocks, origins, strict=True)])
    return np.linalg.lstsq(design, rhs, rcond=None)[0]


@pytest.mark.parametrize("count", [2, 3, 4, 5, 6])
def test_exact_rays_meet_at_the_point(count: int) -> None:
    rng = np.random.default_rng(count)
    origins = _centres(count, rng)
    directions = _rays_through(np.broadcast_to(TARGET, origins.shape), origins, rng)
    np.testing.assert_allclose(midpoint(origins, directions), TARGET, atol=1e-9)
    result = triangulate(origins, directions)
    np.testing.assert_allclose(result.point, TARGET, atol=1e-9)
    assert result.inliers == tuple(range(count))
    np.testing.assert_allclose(result.distances, 0.0, atol=1e-9)


def test_direction_sign_and_origin_along_ray_do_not_matter() -> None:
    rng = np.random.default_rng(1)
    origins = _centres(4, rng)
    directions = _rays_through(np.broadcast_to(TARGET, origins.shape), origins, rng)
    flipped = directions * np.array([1, -1, 1, -1])[:, None]
    slid = origins + directions * rng.uniform(-2, 2, (4, 1))
    np.testing.assert_allclose(midpoint(slid, flipped), TARGET, atol=1e-9)


@pytest.mark.parametrize("count", [2, 3, 5, 6])
def test_midpoint_is_the_least_squares_point(count: int) -> None:
    rng = np.random.default_rng(10 + count)
    origins = _centres(count, rng)
    # Rays that do not meet: through scattered points 1 cm about the target.
    through = TARGET + rng.normal(0, 0.01, (count, 3))
    directions = _rays_through(through, origins, rng)
    point = midpoint(origins, directions)
    np.testing.assert_allclose(point, _least_squares(origins, directions), atol=1e-12)
    # A minimum: the summed squared distance grows in every direction.
    cost = np.sum(ray_distances(point, origins, directions) ** 2)
    for step in np.vstack([np.eye(3), -np.eye(3)]) * 1e-4:
        assert np.sum(ray_distances(point + step, origins, directions) ** 2) > cost


def test_ray_distances_by_hand() -> None:
    origins = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    directions = np.array([[0.0, 0.0, 2.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(ray_distances(np.array([0.3, 0.4, 5.0]), origins, directions), [0.5, np.hypot(0.7, 5.0)])


def test_two_skew_lines_meet_at_their_common_perpendicular_midpoint() -> None:
    # x axis and a line parallel to y through (0, 0, 1): closest points (0,0,0) and (0,0,1).
    origins = np.array([[5.0, 0.0, 0.0], [0.0, -3.0, 1.0]])
    directions = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(midpoint(origins, directions), [0.0, 0.0, 0.5], atol=1e-12)


@pytest.mark.parametrize("count", [3, 4, 6])
def test_small_angular_noise_gives_small_error(count: int) -> None:
    rng = np.random.default_rng(20 + count)
    errors = []
    for _ in range(50):
        origins = _centres(count, rng)
        directions = _perturb(TARGET - origins, 0.001, rng)   # 1 mrad ≈ 0.5 mm at 0.5 m
        errors.append(np.linalg.norm(triangulate(origins, directions).point - TARGET))
    # Each ray misses by about 0.4–0.6 mm; the midpoint is no worse than that.
    assert np.median(errors) < 0.0006
    assert max(errors) < 0.0015


@pytest.mark.parametrize("count", [4, 5])
@pytest.mark.parametrize("wrong", [0, 2])
def test_one_wrong_ray_is_rejected(count: int, wrong: int) -> None:
    rng = np.random.default_rng(30 + count + wrong)
    origins = _centres(count, rng)
    directions = _perturb(TARGET - origins, 0.0003, rng)
    # A wrong view: its ray passes through a point 5 cm from the target.
    elsewhere = TARGET + 0.05 * np.array([0.6, -0.8, 0.0])
    directions[wrong] = elsewhere - origins[wrong]
    naive = midpoint(origins, directions)
    assert np.linalg.norm(naive - TARGET) > 0.003, "the wrong ray should spoil the plain midpoint"
    result = triangulate(origins, directions)
    assert wrong not in result.inliers
    assert result.inliers == tuple(i for i in range(count) if i != wrong)
    assert np.linalg.norm(result.point - TARGET) < 0.001
    assert result.distances[wrong] > 0.01
    assert len(result.distances) == count


def test_consistent_rays_are_all_kept_within_tolerance() -> None:
    rng = np.random.default_rng(40)
    origins = _centres(5, rng)
    directions = _perturb(TARGET - origins, 0.002, rng)
    assert triangulate(origins, directions, tolerance=0.01).inliers == (0, 1, 2, 3, 4)


@pytest.mark.parametrize("count", [0, 1])
def test_fewer_than_two_rays_raise(count: int) -> None:
    origins, directions = np.zeros((count, 3)), np.ones((count, 3))
    with pytest.raises(PerceptionError, match="at least two rays"):
        midpoint(origins, directions)
    with pytest.raises(PerceptionError):
        triangulate(origins, directions)


@pytest.mark.parametrize("count", [2, 4])
def test_parallel_rays_raise(count: int) -> None:
    origins = np.column_stack([np.arange(count) * 0.1, np.zeros(count), np.zeros(count)])
    directions = np.tile([0.0, 0.3, 1.0], (count, 1)) * np.where(np.arange(count) % 2, -1.0, 1.0)[:, None]
    with pytest.raises(PerceptionError, match="parallel"):
        midpoint(origins, directions)
    with pytest.raises(PerceptionError, match="parallel"):
        triangulate(origins, directions)
