"""Grasp criteria of Eq. 4–8 against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.grasping.scores import (
    FRICTION_CONE,
    ScoreWeights,
    centre_preference,
    contact_angle_score,
    grasp_score,
    recovery_score,
    surface_variation,
    task_product,
)


def _tilted(angle: float) -> np.ndarray:
    """A push direction at ``angle`` from pressing straight into a surface with normal +z."""
    return np.array([math.sin(angle), 0.0, -math.cos(angle)])


def test_contact_angle_is_one_for_fingers_pressing_straight_in():
    pushes = np.array([[0, 0, -1.0], [0, 0, 1.0]])
    normals = np.array([[0, 0, 1.0], [0, 0, -1.0]])
    assert contact_angle_score(pushes, normals) == pytest.approx(1.0)


def test_contact_angle_follows_eq5_inside_the_cone():
    # |π − α| = 0.1 and 0.2: (1 − 2·0.1/0.54 + 1 − 2·0.2/0.54) / 2
    pushes = np.array([_tilted(0.1), _tilted(0.2)])
    normals = np.array([[0, 0, 1.0], [0, 0, 1.0]])
    expected = ((1 - 2 * 0.1 / FRICTION_CONE) + (1 - 2 * 0.2 / FRICTION_CONE)) / 2
    assert contact_angle_score(pushes, normals) == pytest.approx(expected)


def test_contact_angle_is_zero_when_any_contact_leaves_the_cone():
    pushes = np.array([_tilted(0.0), _tilted(0.28)])  # 0.28 > θ/2 = 0.27
    normals = np.array([[0, 0, 1.0], [0, 0, 1.0]])
    assert contact_angle_score(pushes, normals) == 0.0


def test_surface_variation_is_zero_on_a_plane_and_a_third_for_isotropic_scatter():
    rng = np.random.default_rng(0)
    plane = np.column_stack([rng.uniform(-1, 1, (500, 2)), np.zeros(500)])
    assert np.all(surface_variation(plane) < 1e-12)
    blob = rng.normal(size=(4000, 3))
    assert np.median(surface_variation(blob, neighbours=200)) == pytest.approx(1 / 3, abs=0.06)


def test_recovery_follows_eq6():
    # (1 − 1/5)(1 − 3·0.1) · (1 − 2/5)(1 − 0)
    assert recovery_score(np.array([0.001, 0.002]), np.array([0.1, 0.0])) == pytest.approx(0.8 * 0.7 * 0.6)
    assert recovery_score(np.array([0.001, 0.005]), np.array([0.0, 0.0])) == 0.0


def test_centre_preference_follows_eq8():
    centre = np.zeros(3)
    points = np.array([[0, 0, 0], [0.05, 0, 0], [0.1, 0, 0]])
    values = centre_preference(points, centre, 0.1)
    assert values == pytest.approx([1.0, 2 / (1 + math.e ** 2), 2 / (1 + math.e ** 4)])


def test_task_product_takes_geometric_means_per_function():
    scores = np.array([[0.25, 1.0, 1.0], [0.5, 0.5, 0.5]])  # two functions over three contacts
    assert task_product(scores) == pytest.approx(0.25 ** (1 / 3) * 0.5)


def test_grasp_score_is_the_normalised_weighted_sum():
    assert grasp_score(1.0, 0.5, 0.0, ScoreWeights(2, 1, 1)) == pytest.approx(0.5 + 0.125)
    with pytest.raises(PerceptionError, match="weights"):
        ScoreWeights(0, 0, 0).normalised()
