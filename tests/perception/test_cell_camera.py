"""The simulated D415 cameras: labelled views of bodies on a table, cast near the labelled ones only."""

from __future__ import annotations

import numpy as np

from joinery.perception.camera import D415, Camera, look_at
from joinery.perception.cell_camera import UNLABELLED, Body, DepthCameras, Sensor, _scene, _view
from joinery.perception.primitives import box
from joinery.se3 import Pose

SENSOR = Sensor(frames=4, edge=0.004)


def _cameras() -> DepthCameras:
    pose = look_at(np.array([0.0, -0.6, 0.5]), np.array([0.0, 0.0, 0.05]))
    return DepthCameras([Camera(D415.scaled(0.25), pose)], SENSOR)


def _bodies(occluder: bool) -> list[Body]:
    cube = box((0.1, 0.1, 0.1))
    bodies = [Body(cube, Pose.translation_only(-0.1, 0.0, 0.05), 0),
              Body(cube, Pose.translation_only(0.1, 0.0, 0.05), 1)]
    if occluder:  # a wall between the camera and body 1
        bodies.append(Body(box((0.12, 0.01, 0.3)), Pose.translation_only(0.1, -0.2, 0.15)))
    return bodies


def test_the_views_label_the_bodies_and_their_points_lie_on_them():
    view, = _cameras().capture(_bodies(occluder=False), np.random.default_rng(0))
    assert set(np.unique(view.owner)) == {UNLABELLED, 0, 1}
    for owner, centre in ((0, (-0.1, 0.0, 0.05)), (1, (0.1, 0.0, 0.05))):
        points = view.points(owner)
        assert len(points) > 50
        assert np.all(np.abs(points - centre).max(axis=1) < 0.05 + 0.006)  # noise: a few mm at grazing incidence
    assert np.all(view.depth[view.owner >= 0] >= 0) and np.count_nonzero(view.depth) > len(view.labels)


def test_an_unlabelled_body_hides_what_it_stands_before():
    cameras = _cameras()
    open_view, = cameras.capture(_bodies(occluder=False), np.random.default_rng(0))
    hidden, = cameras.capture(_bodies(occluder=True), np.random.default_rng(0))
    assert len(hidden.points(1)) < len(open_view.points(1)) / 2
    assert set(np.unique(hidden.labels)) <= {0, 1}


def test_casting_only_the_rays_near_labelled_bodies_gives_the_view_every_ray_gives():
    cameras, bodies = _cameras(), _bodies(occluder=True)
    near, = cameras.capture(bodies, np.random.default_rng(3))
    scene, owner, _ = _scene(bodies)
    every = np.arange(near.depth.size)
    whole = _view(scene, owner, cameras.cameras[0], cameras._rays[0], every, SENSOR, np.random.default_rng(3))
    assert np.array_equal(near.labels, whole.labels) and np.array_equal(near.world_points, whole.world_points)
    labelled = near.owner >= 0
    assert np.array_equal(near.depth[labelled], whole.depth[labelled])
    assert np.count_nonzero(near.depth) < np.count_nonzero(whole.depth)
