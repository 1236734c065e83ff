"""Ground-truth measures: distance to the mesh, exposed and visible surface, precision and recall."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.perception.camera import D415, Camera, orbit
from joinery.perception.evaluation import exposed_samples, score_reconstruction, seen_by, surface_distance
from joinery.perception.mesh import Mesh
from joinery.perception.primitives import box
from joinery.perception.render import Scene

BOX = box((0.1, 0.08, 0.05), (0.0, 0.0, 0.025))
"""A 10 x 8 x 5 cm box resting on the table (z = 0)."""


def test_surface_distance_by_hand() -> None:
    points = np.array([[0.0, 0.0, 0.06], [0.0, 0.0, 0.025], [0.08, 0.0, 0.025], [0.05, 0.04, 0.05], [0.02, 0.01, 0.05]])
    np.testing.assert_allclose(surface_distance(points, BOX), [0.01, 0.025, 0.03, 0.0, 0.0], atol=1e-6)


def test_exact_samples_score_perfectly() -> None:
    rng = np.random.default_rng(0)
    truth, _ = exposed_samples(BOX, 20_000, rng)
    points, _, _ = BOX.sample_surface(20_000, rng)
    score = score_reconstruction(points, BOX, truth)
    assert score.precision == 1.0
    assert score.recall > 0.999
    assert score.fscore == pytest.approx(2 * score.precision * score.recall / (score.precision + score.recall))
    assert score.fscore > 0.999
    assert score.chamfer_mm < 0.5
    assert score.threshold_mm == pytest.approx(2.0)


def test_shifted_points_lose_precision() -> None:
    rng = np.random.default_rng(1)
    truth, _ = exposed_samples(BOX, 20_000, rng)
    points, normals, _ = BOX.sample_surface(20_000, rng)
    exact = score_reconstruction(points, BOX, truth)
    near = score_reconstruction(points + 0.001 * normals, BOX, truth)
    far = score_reconstruction(points + 0.005 * normals, BOX, truth)
    assert near.precision == 1.0
    assert far.precision < 0.01
    assert far.recall < 0.05
    assert far.fscore < near.fscore <= exact.fscore
    assert exact.chamfer_mm < near.chamfer_mm < far.chamfer_mm
    # Points pushed 5 mm out along the normals: every one is 5 mm from the box.
    assert far.chamfer_mm == pytest.approx(5.0, abs=0.5)
    assert score_reconstruction(points + 0.005 * normals, BOX, truth, threshold=0.006).precision == 1.0


def test_partial_reconstruction_loses_recall_not_precision() -> None:
    rng = np.random.default_rng(2)
    truth, _ = exposed_samples(BOX, 20_000, rng)
    points, _, _ = BOX.sample_surface(20_000, rng)
    top = points[points[:, 2] > 0.049]
    score = score_reconstruction(top, BOX, truth)
    assert score.precision == 1.0
    area = 2 * (0.1 * 0.08 + 0.1 * 0.05 + 0.08 * 0.05)
    recovered = 0.1 * 0.08 + 2 * (0.1 + 0.08) * 0.002   # the top and a 2 mm strip of the sides
    assert score.recall == pytest.approx(recovered / area, abs=0.01)


def test_buried_surface_of_overlapping_solids_is_dropped() -> None:
    first = box((0.1, 0.1, 0.1), (0.0, 0.0, 0.0))
    second = box((0.06, 0.06, 0.06), (0.05, 0.0, 0.0))   # x in [0.02, 0.08], sticking out of +x
    mesh = Mesh.from_parts({"body": [first], "knob": [second]})
    assert list(np.unique(mesh.solids)) == [0, 1]
    points, normals = exposed_samples(mesh, 40_000, np.random.default_rng(3))
    assert len(normals) == len(points)
    # Nothing inside either box (beyond the 10 µm the buried test allows at their seam).
    inside_first = (np.abs(points) < 0.05 - 2e-5).all(axis=1)
    inside_second = (np.abs(points - [0.05, 0, 0]) < 0.03 - 2e-5).all(axis=1)
    assert not (inside_first | inside_second).any()
    # The buried area: the knob's inner face and the inner 3 cm of its four sides, and the patch of
    # the body's +x face under the knob.
    total = 6 * 0.1 ** 2 + 6 * 0.06 ** 2
    buried = 0.06 ** 2 + 4 * 0.06 * 0.03 + 0.06 ** 2
    assert len(points) / 40_000 == pytest.approx(1 - buried / total, abs=0.01)
    # The exposed part of the body's +x face (a frame around the knob) is kept.
    on_face = np.abs(points[:, 0] - 0.05) < 1e-9
    assert on_face.any()
    assert (np.abs(points[on_face, 1:]).max(axis=1) >= 0.03 - 2e-5).all()


def test_single_solid_keeps_every_sample() -> None:
    points, _ = exposed_samples(BOX, 5000, np.random.default_rng(4))
    assert len(points) == 5000


@pytest.fixture(scope="module")
def table_scene() -> Scene:
    return Scene(BOX, np.eye(4), np.array([[0.8, 0.2, 0.2]]), table=True)


@pytest.fixture(scope="module")
def box_samples() -> tuple[np.ndarray, np.ndarray]:
    return exposed_samples(BOX, 20_000, np.random.default_rng(5))


def _cameras(elevation: float) -> list[Camera]:
    target = np.array([0.0, 0.0, 0.025])
    return [Camera(D415.scaled(0.25), orbit(target, 0.5, azimuth, elevation)) for azimuth in (30, 120, 210, 300)]


def test_underside_on_the_table_is_unseen_from_above(table_scene: Scene, box_samples) -> None:
    points, normals = box_samples
    seen = seen_by(points, normals, table_scene, _cameras(45))
    underside = normals[:, 2] < -0.99
    top = normals[:, 2] > 0.99
    sides = ~(underside | top)
    assert underside.sum() > 1000
    assert not seen[underside].any()
    assert seen[top].all()
    assert seen[sides].mean() > 0.95


def test_table_occludes_the_underside_from_below(table_scene: Scene, box_samples) -> None:
    """From below the table the underside faces the cameras, but the table top hides it."""
    points, normals = box_samples
    underside = normals[:, 2] < -0.99
    below = _cameras(-45)
    assert not seen_by(points, normals, table_scene, below)[underside].any()
    no_table = Scene(BOX, np.eye(4), np.array([[0.8, 0.2, 0.2]]), table=False)
    assert seen_by(points, normals, no_table, below)[underside].mean() > 0.95


def test_one_camera_sees_only_the_faces_towards_it(table_scene: Scene, box_samples) -> None:
    points, normals = box_samples
    camera = Camera(D415.scaled(0.25), orbit(np.array([0.0, 0.0, 0.025]), 0.5, 0, 30))   # on +x
    seen = seen_by(points, normals, table_scene, [camera])
    assert seen[normals[:, 0] > 0.99].mean() > 0.95
    assert seen[normals[:, 2] > 0.99].mean() > 0.95
    assert not seen[normals[:, 0] < -0.99].any()
    assert not seen[np.abs(normals[:, 1]) > 0.99].any()   # seen edge-on, from just behind
