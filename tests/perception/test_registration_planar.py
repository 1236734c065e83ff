"""The planar registration: a footprint on the table laid onto a known outline by 2D ICP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.registration import principal_axis, register_planar

L_SHAPE = np.array([[0.0, 0.0], [0.12, 0.0], [0.12, 0.02], [0.03, 0.02], [0.03, 0.05], [0.0, 0.05]])
"""A tool-sized outline (m, own frame) with no symmetry: a handle with a head at one end."""


def _placed(polygon: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return polygon @ np.array([[c, s], [-s, c]]) + np.array([x, y])


@pytest.mark.parametrize(("x", "y", "yaw"), [(0.4, -0.2, 0.3), (0.1, 0.3, -2.5), (-0.2, 0.0, math.pi - 0.05)])
def test_a_footprint_is_laid_onto_its_outline_from_the_principal_axes(x, y, yaw):
    fit = register_planar(_placed(L_SHAPE, x, y, yaw), L_SHAPE)
    assert math.hypot(fit.x - x, fit.y - y) < 1e-6 and abs(math.remainder(fit.yaw - yaw, 2 * math.pi)) < 1e-6
    assert -math.pi <= fit.yaw <= math.pi and fit.residual < 2e-4  # boundary samples 1 mm apart, not aligned


def test_a_yaw_prior_alone_keeps_the_fit_near_it():
    rectangle = np.array([[-0.05, -0.01], [0.05, -0.01], [0.05, 0.01], [-0.05, 0.01]])
    footprint = _placed(rectangle, 0.2, 0.1, 0.02)
    fit = register_planar(footprint, rectangle, (0.0,), axes=False)
    assert abs(fit.yaw - 0.02) < 1e-6  # not the half-turned fit, as good for a rectangle
    turned = register_planar(footprint, rectangle, (math.pi,), axes=False)
    assert abs(math.remainder(turned.yaw - 0.02 - math.pi, 2 * math.pi)) < 1e-6


def test_no_start_is_misuse():
    with pytest.raises(PerceptionError, match="no yaw"):
        register_planar(L_SHAPE, L_SHAPE, (), axes=False)


def test_principal_axis_of_a_long_footprint():
    angle, ratio = principal_axis(_placed(L_SHAPE, 0.0, 0.0, 0.7))
    assert abs(math.remainder(angle - 0.7, math.pi)) < 0.2 and ratio > 2
