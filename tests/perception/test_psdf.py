"""Probabilistic SDF fusion (thesis Eq. 1): the Gaussian update, and planes and spheres fused
from rendered views against their analytic surfaces."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import cKDTree

from joinery.errors import PerceptionError
from joinery.perception.camera import D415, Camera, look_at, orbit
from joinery.perception.evaluation import surface_distance
from joinery.perception.measurement import measure
from joinery.perception.noise import add_noise
from joinery.perception.primitives import box, ellipsoid
from joinery.perception.psdf import FusionSettings, PsdfVolume, SurfaceCloud, fuse
from joinery.perception.render import Scene, render

GREY = np.array([[0.8, 0.8, 0.8]])
INTRINSICS = D415.scaled(0.25)
"""320 x 180 px: enough for 2 mm voxels at half a metre."""



def _eq1(mean: np.ndarray, variance: np.ndarray, measurement: np.ndarray,
         measurement_variance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 1 as the thesis writes it, with variances."""
    fused = (mean * measurement_variance + measurement * variance) / (variance + measurement_variance)
    return fused, variance * measurement_variance / (variance + measurement_variance)


# --- The Gaussian update -------------------------------------------------------------------------

def test_fuse_by_hand() -> None:
    # Prior N(1, 4), measurement N(3, 1): mean (1·1 + 3·4) / 5 = 2.6, variance 4·1 / 5 = 0.8.
    mean, variance = _eq1(np.array(1.0), np.array(4.0), np.array(3.0), np.array(1.0))
    assert (mean, variance) == (pytest.approx(2.6), pytest.approx(0.8))
    fused, weight = fuse(np.array(1.0), np.array(1 / 4), np.array(3.0), np.array(1 / 1))
    assert fused == pytest.approx(2.6, rel=1e-12)
    assert weight == pytest.approx(1.25, rel=1e-12)
    assert 1 / weight == pytest.approx(0.8, rel=1e-12)


def test_fuse_is_eq1_in_inverse_variance_form() -> None:
    rng = np.random.default_rng(0)
    mean, measurement = rng.normal(0, 1, 100), rng.normal(0, 1, 100)
    variance, measurement_variance = rng.uniform(0.01, 5, 100), rng.uniform(0.01, 5, 100)
    expected_mean, expected_variance = _eq1(mean, variance, measurement, measurement_variance)
    fused, weight = fuse(mean, 1 / variance, measurement, 1 / measurement_variance)
    np.testing.assert_allclose(fused, expected_mean, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(1 / weight, expected_variance, rtol=1e-12)
    # The fused mean lies between the two and the variance is below both.
    assert ((fused - np.minimum(mean, measurement)) >= -1e-12).all()
    assert ((np.maximum(mean, measurement) - fused) >= -1e-12).all()
    assert (1 / weight < np.minimum(variance, measurement_variance)).all()


def test_unseen_voxel_takes_the_measurement() -> None:
    measurement = np.array([0.3, -0.7, 1.0])
    measurement_weight = np.array([2.0, 0.5, 11.0])
    fused, weight = fuse(np.array([5.0, 0.0, -1.0]), np.zeros(3), measurement, measurement_weight)
    np.testing.assert_array_equal(fused, measurement)
    np.testing.assert_array_equal(weight, measurement_weight)


def test_fusion_order_does_not_matter() -> None:
    rng = np.random.default_rng(1)
    values, weights = rng.normal(0, 1, 5), rng.uniform(0.1, 10, 5)
    results = []
    for order in itertools.permutations(range(5)):
        mean, weight = np.array(0.0), np.array(0.0)
        for i in order:
            mean, weight = fuse(mean, weight, values[i], weights[i])
        results.append((float(mean), float(weight)))
    means, totals = np.array(results).T
    np.testing.assert_allclose(means, np.sum(values * weights) / np.sum(weights), rtol=1e-12)
    np.testing.assert_allclose(totals, np.sum(weights), rtol=1e-12)


# --- Integration of synthetic depth --------------------------------------------------------------

OVERHEAD = Camera(D415.cropped(640 - 32, 360 - 32, 64, 64),
                  look_at(np.array([0.0, 0.0, 0.5]), np.zeros(3), np.array([0.0, 1.0, 0.0])))
"""A 64 x 64 px camera 0.5 m above the origin looking straight down (z-depth d ↔ world z = 0.5 − d)."""

SMALL = FusionSettings(block_count=1000)
"""Default fusion with room for the few blocks a 64 px view allocates (allocation is the cost)."""


def _flat(depth: float, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    shape = (OVERHEAD.intrinsics.height, OVERHEAD.intrinsics.width)
    return np.full(shape, depth, np.float32), np.full(shape, sigma, np.float32)


def _central(cloud: SurfaceCloud) -> np.ndarray:
    """Points well inside the image (the volume's edge has a rim of partial voxels)."""
    return (np.abs(cloud.points[:, :2]) < 0.01).all(axis=1)


def test_integrated_views_fuse_by_inverse_variance() -> None:
    volume = PsdfVolume(SMALL)
    volume.integrate(*_flat(0.500, 0.001), OVERHEAD)
    volume.integrate(*_flat(0.502, 0.002), OVERHEAD)
    assert volume.views == 2
    cloud = volume.extract()
    central = _central(cloud)
    assert central.sum() > 50
    # Eq. 1 with σ 1 and 2 mm: depth (0.500·1 + 0.502·¼) / 1.25 = 0.5004 m, variance 0.8 mm².
    np.testing.assert_allclose(cloud.points[central, 2], 0.5 - 0.5004, atol=5e-5)
    np.testing.assert_allclose(cloud.sigma[central], np.sqrt(0.8e-6), rtol=1e-3)
    np.testing.assert_allclose(cloud.normals[central], np.tile([0, 0, 1], (central.sum(), 1)), atol=1e-3)


@pytest.mark.parametrize("views", [1, 2, 4])
def test_repeated_view_divides_the_variance(views: int) -> None:
    volume = PsdfVolume(SMALL)
    for _ in range(views):
        volume.integrate(*_flat(0.5013, 0.0015), OVERHEAD)
    cloud = volume.extract()
    central = _central(cloud)
    np.testing.assert_allclose(cloud.points[central, 2], 0.5 - 0.5013, atol=5e-5)
    np.testing.assert_allclose(cloud.sigma[central], np.sqrt(0.0015 ** 2 / views), rtol=1e-3)


def test_variance_at_voxels_is_the_inverse_weight() -> None:
    volume = PsdfVolume(SMALL)
    volume.integrate(*_flat(0.5, 0.001), OVERHEAD)
    volume.integrate(*_flat(0.501, 0.003), OVERHEAD)
    grid = volume.grid
    coordinates, indices = grid.voxel_coordinates_and_flattened_indices(grid.hashmap().active_buf_indices())
    coordinates, indices = coordinates.numpy().astype(float), indices.numpy()
    weight = grid.attribute("weight").numpy().reshape(-1)[indices]
    observed = np.flatnonzero(weight > 0)
    assert len(observed) > 1000
    pick = np.random.default_rng(2).choice(observed, 500, replace=False)
    variance = volume.variance_at(coordinates[pick] + 1e-7)
    np.testing.assert_allclose(variance, 1e-6 / weight[pick], rtol=1e-3)
    # Weights are 1/σ² in 1/mm²: 1 from the first view, 1 + 1/9 where both saw the voxel.
    levels = np.array([1.0, 1 + 1 / 9, 1 / 9])
    assert np.isclose(weight[observed][:, None], levels, rtol=1e-5).any(axis=1).all()
    assert np.isclose(weight[observed], 1 + 1 / 9, rtol=1e-5).mean() > 0.5
    far = np.array([[5.0, 5.0, 5.0]])
    assert volume.variance_at(far)[0] == np.inf


def test_two_views_pass_max_sigma() -> None:
    volume = PsdfVolume(replace(SMALL, max_sigma=0.004))
    volume.integrate(*_flat(0.5, 0.005), OVERHEAD)
    volume.integrate(*_flat(0.5, 0.005), OVERHEAD)   # two views: σ 3.5 mm < 4 mm
    cloud = volume.extract()
    assert (cloud.sigma[_central(cloud)] < 0.004).all()


def test_surface_beyond_max_sigma_is_dropped() -> None:
    volume = PsdfVolume(replace(SMALL, max_sigma=0.004))
    volume.integrate(*_flat(0.5, 0.005), OVERHEAD)   # one view: σ 5 mm > 4 mm everywhere
    with pytest.raises(PerceptionError, match="no surface"):
        volume.extract()


def test_empty_view_raises() -> None:
    volume = PsdfVolume(SMALL)
    with pytest.raises(PerceptionError, match="view 1"):
        volume.integrate(*_flat(0.0, 0.001), OVERHEAD)
    assert volume.views == 0


def test_extract_from_empty_volume_raises() -> None:
    with pytest.raises(PerceptionError, match="0 view"):
        PsdfVolume(SMALL).extract()


# --- A plane ---------------------------------------------------------------------------------------

PLANE_Z = 0.04
PLATE = box((0.2, 0.2, PLANE_Z), (0.0, 0.0, PLANE_Z / 2))


def _fuse(scene: Scene, cameras: list[Camera], seeds: list[int | None]) -> SurfaceCloud:
    volume = PsdfVolume()
    for camera, seed in zip(cameras, seeds, strict=True):
        view = render(scene, camera)
        if seed is not None:
            view = add_noise(view, np.random.default_rng(seed))
        m = measure(view)
        volume.integrate(m.depth, m.sigma, camera)
    return volume.extract()


@pytest.fixture(scope="module")
def plane_clouds() -> dict[tuple[str, int], SurfaceCloud]:
    """The plate fused from its first 1, 3 and 5 views (60° elevation, 0.5 m), clean and noisy."""
    scene = Scene(PLATE, np.eye(4), GREY, table=False)
    cameras = [Camera(INTRINSICS, orbit(np.array([0.0, 0.0, PLANE_Z]), 0.5, 45 + 72 * i, 60)) for i in range(5)]
    clouds = {}
    for count in (1, 3, 5):
        clouds["clean", count] = _fuse(scene, cameras[:count], [None] * count)
        clouds["noisy", count] = _fuse(scene, cameras[:count], list(range(count)))
    return clouds


def _top(cloud: SurfaceCloud) -> np.ndarray:
    """Points over the top face, 1 cm clear of its edges."""
    return (np.abs(cloud.points[:, :2]) < 0.09).all(axis=1) & (cloud.points[:, 2] > PLANE_Z / 2)


@pytest.mark.parametrize("count", [1, 3, 5])
def test_clean_plane_lies_on_the_analytic_plane(plane_clouds, count: int) -> None:
    cloud = plane_clouds["clean", count]
    top = _top(cloud)
    assert top.sum() > 10_000
    distance = np.abs(cloud.points[top, 2] - PLANE_Z)
    assert np.median(distance) < 0.0005
    assert distance.max() < 0.002
    # Nothing off the plate (its sides and corners are within a voxel of the mesh).
    assert surface_distance(cloud.points, PLATE).max() < 0.0025


@pytest.mark.parametrize("count", [1, 3, 5])
def test_noisy_plane_lies_on_the_analytic_plane(plane_clouds, count: int) -> None:
    cloud = plane_clouds["noisy", count]
    top = _top(cloud)
    assert top.sum() > 10_000
    distance = np.abs(cloud.points[top, 2] - PLANE_Z)
    assert np.median(distance) < 0.0005
    assert distance.max() < 0.002


@pytest.mark.parametrize("kind", ["clean", "noisy"])
def test_plane_normals_and_sigma(plane_clouds, kind: str) -> None:
    for count in (1, 3, 5):
        cloud = plane_clouds[kind, count]
        top = _top(cloud)
        assert np.median(cloud.normals[top, 2]) > 0.95
        assert np.mean(np.abs(np.linalg.norm(cloud.normals, axis=1) - 1) < 1e-6) > 0.999
        assert np.isfinite(cloud.sigma).all()
        assert (cloud.sigma > 0).all()
        assert (cloud.sigma <= FusionSettings().max_sigma * 1.001).all()


def test_extracted_normals_are_unit(plane_clouds) -> None:
    for cloud in plane_clouds.values():
        np.testing.assert_allclose(np.linalg.norm(cloud.normals, axis=1), 1.0, atol=1e-6)


@pytest.mark.parametrize("kind", ["clean", "noisy"])
def test_more_views_lower_the_plane_sigma(plane_clouds, kind: str) -> None:
    medians = [np.median(plane_clouds[kind, n].sigma[_top(plane_clouds[kind, n])]) for n in (1, 3, 5)]
    assert medians[0] > medians[1] > medians[2]


def test_plane_sigma_is_calibrated(plane_clouds) -> None:
    for count in (1, 3, 5):
        cloud = plane_clouds["noisy", count]
        top = _top(cloud)
        distance = np.abs(cloud.points[top, 2] - PLANE_Z)
        within = np.mean(distance <= 2 * cloud.sigma[top])
        assert 0.8 <= within <= 1.0


# --- A sphere ---------------------------------------------------------------------------------------

CENTRE = np.array([0.0, 0.0, 0.1])
RADIUS = 0.04
SPHERE = ellipsoid((RADIUS,) * 3, tuple(CENTRE), segments=128)
SPHERE_VIEWS = 6


def _sphere_cameras() -> list[Camera]:
    """Around the floating sphere, alternately 25° above and below its equator."""
    return [Camera(INTRINSICS, orbit(CENTRE, 0.45, 60 * i, 25 if i % 2 == 0 else -25)) for i in range(SPHERE_VIEWS)]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def sphere_clouds() -> dict[tuple[str, int], SurfaceCloud]:
    """The sphere fused from its first 1..6 views, clean and noisy."""
    scene = Scene(SPHERE, np.eye(4), GREY, table=False)
    cameras = _sphere_cameras()
    clouds = {}
    for kind in ("clean", "noisy"):
        volume = PsdfVolume()
        for count, camera in enumerate(cameras, start=1):
            view = render(scene, camera)
            if kind == "noisy":
                view = add_noise(view, np.random.default_rng(100 + count))
            m = measure(view)
            volume.integrate(m.depth, m.sigma, camera)
            clouds[kind, count] = volume.extract()
    return clouds


def test_polyhedral_sphere_is_close_to_the_analytic_one() -> None:
    samples = CENTRE + RADIUS * _unit(np.random.default_rng(3).standard_normal((2000, 3)))
    assert surface_distance(samples, SPHERE).max() < 1e-4


@pytest.mark.parametrize(("kind", "median_mm", "p95_mm"), [("clean", 0.5, 1.0), ("noisy", 0.5, 2.5)])
def test_sphere_lies_on_the_analytic_sphere(sphere_clouds, kind: str, median_mm: float, p95_mm: float) -> None:
    cloud = sphere_clouds[kind, SPHERE_VIEWS]
    offset = cloud.points - CENTRE
    error = np.abs(np.linalg.norm(offset, axis=1) - RADIUS)
    assert np.median(error) < median_mm / 1000
    assert np.percentile(error, 95) < p95_mm / 1000
    if kind == "clean":
        assert error.max() < 0.0025
    normal_agreement = np.einsum("ij,ij->i", cloud.normals, _unit(offset))
    assert np.median(normal_agreement) > 0.95
    assert np.isfinite(cloud.sigma).all() and (cloud.sigma > 0).all()


@pytest.mark.parametrize("kind", ["clean", "noisy"])
def test_sphere_coverage_grows_and_sigma_falls_with_views(sphere_clouds, kind: str) -> None:
    truth = CENTRE + RADIUS * _unit(np.random.default_rng(4).standard_normal((4000, 3)))
    coverage, sizes, sigmas = [], [], []
    for count in range(1, SPHERE_VIEWS + 1):
        cloud = sphere_clouds[kind, count]
        coverage.append(np.mean(cKDTree(cloud.points).query(truth)[0] <= 0.002))
        sizes.append(len(cloud))
        sigmas.append(np.median(cloud.sigma))
    assert all(later > earlier for earlier, later in itertools.pairwise(coverage)), coverage
    assert all(later > earlier for earlier, later in itertools.pairwise(sizes)), sizes
    assert coverage[0] < 0.35 and coverage[-1] > 0.9
    assert sigmas[-1] < sigmas[0]


def test_fusion_is_deterministic_per_seed() -> None:
    scene = Scene(PLATE, np.eye(4), GREY, table=False)
    cameras = [Camera(INTRINSICS, orbit(np.array([0.0, 0.0, PLANE_Z]), 0.5, azimuth, 60)) for azimuth in (0, 120)]
    first, again = _fuse(scene, cameras, [7, 8]), _fuse(scene, cameras, [7, 8])
    order, order_again = np.lexsort(first.points.T), np.lexsort(again.points.T)
    np.testing.assert_array_equal(first.points[order], again.points[order_again])
    np.testing.assert_array_equal(first.sigma[order], again.sigma[order_again])
    np.testing.assert_array_equal(first.normals[order], again.normals[order_again])
