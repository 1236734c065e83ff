"""The perception pipeline end to end: scan, the three-level result and its files, `joinery scan`."""

from __future__ import annotations

import json

import numpy as np
import open3d as o3d
import pytest
from scipy.spatial import cKDTree

from joinery.errors import PerceptionError
from joinery.executive.cli import EXIT_BAD_INPUT, EXIT_OK, main
from joinery.perception.keypoints.training import train
from joinery.perception.objects import make_instance
from joinery.perception.scan import ScanSettings, scan
from tests.perception.helpers import TINY


@pytest.fixture(scope="module")
def cup_model(tmp_path_factory):
    model = train("cup", TINY, seed=0)
    return model, model.save(tmp_path_factory.mktemp("models") / "cup.pt")


@pytest.fixture(scope="module")
def cup_scan(cup_model):
    return scan(make_instance("cup", 1000), cup_model[0], ScanSettings(views=3), seed=1, every_view=True)


def test_scan_gives_a_surface_near_the_true_cup_with_sigma(cup_scan):
    instance = make_instance("cup", 1000)
    cloud = cup_scan.clouds[-1]
    true_mesh = instance.mesh.transformed(cup_scan.pose)
    from joinery.perception.evaluation import surface_distance

    distance = surface_distance(cloud.points, true_mesh)
    assert len(cloud) > 5000 and np.median(distance) < 0.001
    assert np.all(np.isfinite(cloud.sigma)) and np.all(cloud.sigma > 0)
    assert [len(c) for c in cup_scan.clouds] == sorted(len(c) for c in cup_scan.clouds)
    first, last = cup_scan.clouds[0], cup_scan.clouds[-1]
    _, nearest = cKDTree(last.points).query(first.points)
    assert np.median(last.sigma[nearest]) < np.median(first.sigma)  # more views: surface seen before is surer


def test_scan_result_is_the_three_level_representation(cup_scan):
    perceived = cup_scan.perceived
    assert perceived.object_class == "cup"
    assert perceived.keypoints.shape == (5, 3) and np.all(np.isfinite(perceived.keypoints))
    assert len(perceived.frames) == 2 * len(perceived.links)
    for frame in perceived.frames:
        rotation = frame.pose[:3, :3]
        assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9)
    assert len(perceived.detections) == 3 and all(uv.shape == (5, 2) for uv in perceived.detections)


def test_scan_is_deterministic_for_a_seed(cup_model, cup_scan):
    again = scan(make_instance("cup", 1000), cup_model[0], ScanSettings(views=3), seed=1, every_view=True)
    assert np.array_equal(again.clouds[-1].points, cup_scan.clouds[-1].points)
    assert np.array_equal(again.perceived.keypoints, cup_scan.perceived.keypoints)


@pytest.mark.slow
def test_joinery_scan_writes_cloud_keypoints_and_pictures(cup_model, tmp_path, capsys):
    assert main(["scan", "cup", "--instance", "1001", "--views", "3", "--seed", "2",
                 "--model", str(cup_model[1]), "--out", str(tmp_path)]) == EXIT_OK
    assert "surface points" in capsys.readouterr().out
    cloud = o3d.t.io.read_point_cloud(str(tmp_path / "cloud.ply"))
    assert cloud.point.positions.shape[0] > 5000 and cloud.point.sigma.shape[1] == 1
    assert float(cloud.point.sigma.min().item()) > 0
    record = json.loads((tmp_path / "keypoints.json").read_text())
    assert record["class"] == "cup" and record["instance"] == 1001
    assert set(record["keypoints"]) == {"base_centre", "rim_centre", "handle_top", "handle_outer", "handle_bottom"}
    assert all(len(entry["position"]) == 3 for entry in record["keypoints"].values())
    assert {link["part"] for link in record["links"]} <= {"body", "handle"}
    for picture in ("uncertainty.png", "keypoints.png"):
        assert (tmp_path / picture).stat().st_size > 10_000


def test_joinery_scan_rejects_an_unknown_class(capsys):
    assert main(["scan", "teapot"]) == EXIT_BAD_INPUT
    error = capsys.readouterr().err
    assert "teapot" in error and "screwdriver" in error


def test_a_scan_with_one_view_cannot_triangulate(cup_model):
    # (joinery scan refuses --views 1 before scanning: tests/executive/test_perception_cli.py)
    with pytest.raises(PerceptionError, match="two views"):
        scan(make_instance("cup", 1000), cup_model[0], ScanSettings(views=1), seed=1)


def test_a_segment_of_views_is_perceived_without_an_instance(cup_model, cup_scan):
    from joinery.perception.measurement import measure
    from joinery.perception.scan import perceive_segment

    views = cup_scan.views
    measured = [measure(view) for view in views]
    masks = [view.mask & (view.depth > 0) for view in views]
    perceived = perceive_segment("cup", views, measured, masks, cup_model[0])
    assert perceived.object_class == "cup" and len(perceived.cloud) > 1000
    assert perceived.keypoint_names == make_instance("cup", 0).keypoint_names and perceived.keypoints.shape == (5, 3)
    assert all(len(used) >= 2 for used in perceived.views_used) and len(perceived.detections) == len(views)
    surface = perceive_segment("cup", views, measured, masks, None)
    assert len(surface.keypoints) == 0 and not surface.frames and np.array_equal(surface.cloud.points,
                                                                                 perceived.cloud.points)
    with pytest.raises(PerceptionError, match="fewer than 60 pixels"):
        perceive_segment("cup", views, measured, [np.zeros_like(m) for m in masks], None)
