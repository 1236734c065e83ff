"""From a segmented view to depth with per-pixel σ under the D415 model, from measured data alone."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import ndimage

from joinery.errors import PerceptionError
from joinery.perception.camera import D415, Camera, look_at, orbit
from joinery.perception.measurement import MeasurementSettings, measure
from joinery.perception.noise import add_noise, sigma_mm
from joinery.perception.primitives import box
from joinery.perception.render import Scene, render

PLANE_TOP = 0.04
RAW = MeasurementSettings(window_px=0)
CENTRE = D415.cropped(640 - 100, 360 - 100, 200, 100)
"""The central 200 px of the D415 at half resolution: rays within 8° of the optical axis."""


@pytest.fixture(scope="module")
def plate_scene() -> Scene:
    """A 1 m plate whose top face is the plane z = 4 cm (no table)."""
    return Scene(box((1.0, 1.0, PLANE_TOP), (0.0, 0.0, PLANE_TOP / 2)), np.eye(4), np.array([[0.8, 0.8, 0.8]]),
                 table=False)


def _plane_view(scene: Scene, incidence_deg: float):
    """The plate's centre 0.5 m away along a ray at ``incidence_deg`` to its normal."""
    camera = Camera(CENTRE, orbit(np.array([0.0, 0.0, PLANE_TOP]), 0.5, 30.0, 90.0 - incidence_deg))
    return render(scene, camera)


def _interior(measured: np.ndarray, margin: int = 6) -> np.ndarray:
    return ndimage.binary_erosion(measured > 0, iterations=margin)


def test_empty_mask_raises_naming_the_view(plate_scene: Scene) -> None:
    view = _plane_view(plate_scene, 30)
    empty = replace(view, mask=np.zeros_like(view.mask))
    with pytest.raises(PerceptionError, match="mask is empty") as error:
        measure(empty)
    assert "view from the camera at" in str(error.value)
    assert str(np.round(view.camera.centre, 3).tolist()) in str(error.value)


def test_view_missing_the_object_raises() -> None:
    cup_sized = Scene(box((0.08, 0.08, 0.1), (0.0, 0.0, 0.05)), np.eye(4), np.array([[0.8, 0.2, 0.2]]))
    away = Camera(D415.scaled(0.125), look_at(np.array([0.0, 0.0, 0.5]), np.array([0.0, 1.0, 0.3])))
    view = render(cup_sized, away)
    assert (view.depth > 0).any(), "the camera sees the table"
    assert not view.mask.any()
    with pytest.raises(PerceptionError, match="misses the object"):
        measure(view)


def test_noise_free_plane_keeps_rendered_depth(plate_scene: Scene) -> None:
    view = _plane_view(plate_scene, 40)
    raw = measure(view, RAW)
    inside = raw.depth > 0
    np.testing.assert_array_equal(raw.depth[inside], view.depth[inside])
    averaged = measure(view)
    inside = _interior(averaged.depth)
    # On a plane the neighbourhood mean moves noise-free depth by less than the σ it reports
    # (a slight bias from weights that vary along the slope, not zero).
    shift = np.abs(averaged.depth[inside] - view.depth[inside])
    assert shift.max() < 2e-4
    assert (shift < averaged.sigma[inside]).all()


def test_measurement_covers_only_the_eroded_mask() -> None:
    box_scene = Scene(box((0.1, 0.1, 0.05), (0.0, 0.0, 0.025)), np.eye(4), np.array([[0.8, 0.2, 0.2]]))
    view = render(box_scene, Camera(D415.scaled(0.25), orbit(np.array([0, 0, 0.025]), 0.5, 30, 50)))
    assert view.mask.sum() > 1000 and (view.depth[~view.mask] > 0).any()   # object and table
    for settings in (RAW, MeasurementSettings()):
        m = measure(view, settings)
        measured = m.depth > 0
        assert m.depth.shape == view.depth.shape and m.depth.dtype == np.float32
        np.testing.assert_array_equal(measured, ndimage.binary_erosion(view.mask, iterations=2))
        np.testing.assert_array_equal(m.sigma > 0, measured)
        assert np.isfinite(m.sigma).all()
        assert m.camera is view.camera


@pytest.mark.parametrize("incidence_deg", [0.0, 30.0, 45.0, 60.0])
def test_raw_sigma_matches_the_noise_model(plate_scene: Scene, incidence_deg: float) -> None:
    """Before averaging, σ from the measured depth's normals is Eq. 9–11 at the true incidence."""
    clean = _plane_view(plate_scene, incidence_deg)
    noisy = add_noise(clean, np.random.default_rng(int(incidence_deg)))
    m = measure(noisy, RAW)
    inside = _interior(m.depth)
    assert inside.sum() > 5000
    fx = clean.camera.intrinsics.fx
    truth = sigma_mm(clean.depth * 1000.0, clean.incidence, fx) / 1000.0
    ratio = m.sigma[inside] / truth[inside]
    assert np.median(ratio) == pytest.approx(1.0, abs=0.15)
    nominal = sigma_mm(np.array(500.0), np.array(math.radians(incidence_deg)), fx) / 1000.0
    assert np.median(m.sigma[inside]) == pytest.approx(nominal, rel=0.15)
    # Calibrated: the actual depth error, standardised by the estimated σ, has unit spread.
    z = (m.depth[inside] - clean.depth[inside]) / m.sigma[inside]
    assert np.std(z) == pytest.approx(1.0, abs=0.15)


@pytest.mark.parametrize("incidence_deg", [20.0, 45.0])
def test_averaging_reduces_sigma_and_error(plate_scene: Scene, incidence_deg: float) -> None:
    clean = _plane_view(plate_scene, incidence_deg)
    noisy = add_noise(clean, np.random.default_rng(100 + int(incidence_deg)))
    raw, averaged = measure(noisy, RAW), measure(noisy, MeasurementSettings(window_px=2))
    inside = _interior(raw.depth)
    # A 5 x 5 window of about equally good pixels: σ of the mean ≈ σ / 5.
    assert np.median(averaged.sigma[inside]) < 0.25 * np.median(raw.sigma[inside])
    assert np.median(averaged.sigma[inside]) > 0.15 * np.median(raw.sigma[inside])
    raw_error = np.sqrt(np.mean((raw.depth[inside] - clean.depth[inside]) ** 2))
    averaged_error = np.sqrt(np.mean((averaged.depth[inside] - clean.depth[inside]) ** 2))
    assert averaged_error < 0.4 * raw_error
    wider = measure(noisy, MeasurementSettings(window_px=3))
    assert np.median(wider.sigma[inside]) < np.median(averaged.sigma[inside])


def test_averaged_sigma_is_calibrated_on_a_frontal_plane(plate_scene: Scene) -> None:
    clean = _plane_view(plate_scene, 0.0)
    noisy = add_noise(clean, np.random.default_rng(3))
    m = measure(noisy)
    inside = _interior(m.depth)
    z = (m.depth[inside] - clean.depth[inside]) / m.sigma[inside]
    assert np.std(z) == pytest.approx(1.0, abs=0.15)


@pytest.mark.parametrize("incidence_deg", [45.0, 60.0])
def test_averaged_sigma_is_calibrated_on_a_slanted_plane(plate_scene: Scene, incidence_deg: float) -> None:
    clean = _plane_view(plate_scene, incidence_deg)
    noisy = add_noise(clean, np.random.default_rng(4))
    m = measure(noisy)
    inside = _interior(m.depth)
    z = (m.depth[inside] - clean.depth[inside]) / m.sigma[inside]
    assert np.std(z) == pytest.approx(1.0, abs=0.2)


@pytest.fixture(scope="module")
def crease_view():
    """A 15 cm cube seen from 30° elevation: the top face at 67° incidence (σ ≈ 2 mm) meets the
    front face at 23° (σ ≈ 0.5 mm) along a crease."""
    cube = Scene(box((0.15, 0.15, 0.15), (0.0, 0.0, 0.075)), np.eye(4), np.array([[0.8, 0.8, 0.8]]), table=False)
    camera = Camera(D415.scaled(0.5), orbit(np.array([0.0, 0.0, 0.075]), 0.5, 0.0, 30.0))
    clean = render(cube, camera)
    surface = camera.back_project(clean.depth)
    top = clean.mask & (surface[..., 2] > 0.1499)
    front = clean.mask & ~top
    return clean, add_noise(clean, np.random.default_rng(0)), top, ndimage.distance_transform_edt(~front)


def test_raw_sigma_matches_the_noise_model_away_from_a_crease(crease_view) -> None:
    clean, noisy, top, pixels_from_front = crease_view
    m = measure(noisy, RAW)
    truth = sigma_mm(clean.depth * 1000.0, clean.incidence, clean.camera.intrinsics.fx) / 1000.0
    band = top & (m.depth > 0) & (pixels_from_front > 6) & (pixels_from_front <= 20)
    assert band.sum() > 1000
    assert np.median(m.sigma[band] / truth[band]) == pytest.approx(1.0, abs=0.15)


@pytest.mark.xfail(reason="known limitation (docs/perception.md): normals from depth smoothed across a crease "
                          "give the steep face a shallower incidence within ~3 px of the edge, so its sigma is "
                          "underestimated there", strict=True)
def test_raw_sigma_matches_the_noise_model_next_to_a_crease(crease_view) -> None:
    clean, noisy, top, pixels_from_front = crease_view
    m = measure(noisy, RAW)
    truth = sigma_mm(clean.depth * 1000.0, clean.incidence, clean.camera.intrinsics.fx) / 1000.0
    band = top & (m.depth > 0) & (pixels_from_front <= 3)
    assert band.sum() > 300
    assert np.median(m.sigma[band] / truth[band]) == pytest.approx(1.0, abs=0.15)


def test_measurement_is_deterministic(plate_scene: Scene) -> None:
    noisy = add_noise(_plane_view(plate_scene, 30), np.random.default_rng(9))
    first, again = measure(noisy), measure(noisy)
    np.testing.assert_array_equal(first.depth, again.depth)
    np.testing.assert_array_equal(first.sigma, again.sigma)
