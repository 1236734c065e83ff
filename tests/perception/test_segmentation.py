"""Table-top segmentation (RANSAC plane, DBSCAN clusters) on scenes from the project's ray-caster.

Scenes: procedural held-out instances placed on the table, three noisy D415 views at 0.45 m,
each view's measured depth (``measure`` with every returning pixel, not the renderer's mask)
back-projected into one world cloud. Ground truth for evaluation only: the renderer's part
labels say which object each pixel shows.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.camera import D415, Camera, orbit
from joinery.perception.measurement import measure
from joinery.perception.mesh import Mesh
from joinery.perception.noise import add_noise
from joinery.perception.objects import make_instance
from joinery.perception.render import Scene, render
from joinery.perception.segmentation import (
    SegmentationSettings,
    fit_table,
    match_segments,
    segment_table_top,
)
from tests.perception.helpers import pose_of, rotation_about

Z = np.array([0.0, 0.0, 1.0])


def _scene(placed: list[tuple[str, float, tuple[float, float]]]) -> tuple[Scene, np.ndarray]:
    """Instances 1000 of the classes at (yaw, (x, y)) on the table, joined into one mesh; the
    object number (-1: none) of every part of the joined mesh."""
    meshes, colours, owner = [], [], []
    for number, (object_class, yaw, (x, y)) in enumerate(placed):
        instance = make_instance(object_class, 1000)
        meshes.append(instance.mesh.transformed(pose_of(rotation_about(Z, yaw), np.array([x, y, 0.0]))))
        colours.append(instance.colours)
        owner.extend([number] * len(instance.mesh.part_names))
    return Scene(Mesh.joined(meshes), np.eye(4), np.concatenate(colours)), np.array(owner)


def _cloud(scene: Scene, owner: np.ndarray, seed: int = 0, views: int = 3, target: np.ndarray | None = None,
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measured world points (N, 3) within 0.3 m of the target (default: the scene's middle) on
    the table, their σ (N,) and true object number (N,) (-1: the table)."""
    rng = np.random.default_rng(seed)
    if target is None:
        low, high = scene.mesh.bounds()
        target = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, 0.0])
    points, sigmas, labels = [], [], []
    for i in range(views):
        camera = Camera(D415, orbit(target, 0.45, 360.0 * i / views + 20.0, 60.0))
        view = add_noise(render(scene, camera), rng)
        measured = measure(replace(view, mask=view.depth > 0))
        keep = measured.depth > 0
        points.append(camera.back_project(measured.depth)[keep])
        sigmas.append(measured.sigma[keep])
        labels.append(np.where(view.mask, owner[np.maximum(view.part, 0)], -1)[keep])
    cloud, sigma, label = np.concatenate(points), np.concatenate(sigmas), np.concatenate(labels)
    near = np.linalg.norm(cloud[:, :2] - target[:2], axis=1) < 0.3  # the workbench in front of the camera
    return cloud[near], sigma[near], label[near]


@pytest.fixture(scope="module")
def two_tools():
    scene, owner = _scene([("hammer", 0.3, (-0.02, -0.09)), ("cup", 0.0, (0.03, 0.09))])
    return _cloud(scene, owner)


def _truth(label: np.ndarray, objects: int) -> list[np.ndarray]:
    return [np.flatnonzero(label == k) for k in range(objects)]


def test_two_tools_are_two_segments_matching_the_truth(two_tools):
    cloud, sigma, label = two_tools
    result = segment_table_top(cloud, sigma=sigma)
    assert result.plane.normal @ Z > 1 - 1e-6 and abs(result.plane.offset) < 3e-4  # the table is z = 0
    assert len(result.segments) == 2
    matches = match_segments(result.segments, _truth(label, 2))
    assert [m.segment for m in matches] == [0, 1]  # sorted by x: the hammer (x -0.02) first
    hammer, cup = matches
    assert hammer.precision > 0.999 and hammer.recall > 0.92  # measured 0.99996, 0.939
    assert cup.precision > 0.99 and cup.recall > 0.95  # measured 0.9947, 0.965
    first, second = result.segments
    assert first.sigma is not None and np.array_equal(first.sigma, sigma[first.indices])
    assert first.normals is None
    assert np.allclose(first.points, cloud[first.indices])
    assert 0.020 < first.height < 0.030 and 0.085 < second.height < 0.10  # hammer 23 mm, cup 89 mm tall
    assert 0.25 < first.obb_extent.max() < 0.29  # the hammer is 0.27 m long
    assert np.allclose(first.obb_rotation.T @ first.obb_rotation, np.eye(3))


def test_same_input_gives_the_same_segments(two_tools):
    cloud, sigma, _ = two_tools
    once, again = segment_table_top(cloud, sigma=sigma), segment_table_top(cloud, sigma=sigma)
    assert np.array_equal(once.plane.normal, again.plane.normal) and once.plane.offset == again.plane.offset
    assert len(once.segments) == len(again.segments)
    for a, b in zip(once.segments, again.segments, strict=True):
        assert np.array_equal(a.indices, b.indices) and np.array_equal(a.obb_extent, b.obb_extent)


def test_a_flat_spoon_survives_the_height_threshold():
    scene, owner = _scene([("spoon", 0.7, (0.0, 0.0))])
    cloud, sigma, label = _cloud(scene, owner, seed=1)
    result = segment_table_top(cloud, sigma=sigma)
    assert len(result.segments) == 1
    (match,) = match_segments(result.segments, _truth(label, 1))
    assert match.precision > 0.999 and match.recall > 0.85  # measured 0.9998, 0.870
    assert result.segments[0].height < 0.012  # the spoon is 10.7 mm high (bowl), its handle 4 mm


@pytest.mark.parametrize(("gap", "segments"), [(0.003, 1), (0.02, 2)])
def test_tools_a_few_mm_apart_merge_and_apart_separate(gap, segments):
    width = float(np.ptp(make_instance("spoon", 1000).mesh.vertices[:, 1]))
    scene, owner = _scene([("spoon", 0.0, (0.0, 0.0)), ("spoon", 0.0, (0.0, width + gap))])
    cloud, sigma, label = _cloud(scene, owner, seed=2)
    result = segment_table_top(cloud, sigma=sigma)
    assert len(result.segments) == segments
    matches = match_segments(result.segments, _truth(label, 2))
    if segments == 1:  # one segment holds both spoons: it is assigned to one of them, precision about 1/2
        assert sum(m.segment is not None for m in matches) == 1
        assert np.isin(np.flatnonzero(label >= 0), result.segments[0].indices).mean() > 0.8
    else:
        assert all(m.precision > 0.998 and m.recall > 0.85 for m in matches)  # 0.9990+, 0.865+


def test_an_empty_table_gives_no_segments():
    scene, owner = _scene([("spoon", 0.0, (1.2, 0.0))])  # the only tool lies outside the workbench crop
    cloud, sigma, label = _cloud(scene, owner, views=1, target=np.array([0.6, 0.0, 0.0]))
    assert len(cloud) > 100_000 and np.all(label == -1)
    result = segment_table_top(cloud, sigma=sigma)
    assert result.segments == () and result.plane.normal @ Z > 1 - 1e-6


def test_no_plane_or_no_points_is_a_perception_error():
    with pytest.raises(PerceptionError, match="0 points"):
        segment_table_top(np.zeros((0, 3)))
    blob = np.random.default_rng(0).uniform(-0.1, 0.1, (20_000, 3))
    with pytest.raises(PerceptionError, match="no table plane"):
        segment_table_top(blob)
    grid = np.stack(np.meshgrid(np.linspace(0, 0.5, 100), np.linspace(0, 0.5, 100)), axis=-1).reshape(-1, 2)
    wall = np.column_stack([np.zeros(len(grid)), grid])  # the plane x = 0
    with pytest.raises(PerceptionError, match="tilted 90.0°"):
        fit_table(wall)
    with pytest.raises(PerceptionError, match="sigma of shape"):
        segment_table_top(wall, sigma=np.ones(3))


def test_a_plane_without_noise_and_sigma_is_found_exactly():
    grid = np.stack(np.meshgrid(np.linspace(-0.3, 0.3, 300), np.linspace(-0.3, 0.3, 300)), axis=-1).reshape(-1, 2)
    tilt = rotation_about(np.array([1.0, 0.0, 0.0]), math.radians(10.0))
    table = np.column_stack([grid, np.full(len(grid), 0.7)]) @ tilt.T
    box = np.random.default_rng(0).uniform([-0.05, -0.05, 0.705], [0.05, 0.05, 0.74], (5000, 3)) @ tilt.T
    result = segment_table_top(np.concatenate([table, box]), settings=SegmentationSettings(up=(0.0, 0.0, 1.0)))
    assert np.allclose(result.plane.normal, tilt @ Z, atol=1e-9) and result.plane.offset == pytest.approx(-0.7)
    (segment,) = result.segments  # a sparse sample of a volume: DBSCAN leaves a few isolated points out
    assert np.all(segment.indices >= len(table)) and len(segment) > 0.95 * len(box)
