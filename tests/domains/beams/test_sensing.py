"""The camera observer: views of the cell, registration of each beam and peg, the tracked belief."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from joinery.domains.beams.cell.world import ROBOT, SimWorld
from joinery.domains.beams.perception.camera import CellCameras
from joinery.domains.beams.perception.sensing import CameraPoses
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.plugin import BeamCellTask, BeamEpisode
from joinery.perception.registration import ModelCloud, register, register_upright
from joinery.se3 import Pose, pose_error
from joinery.skills.sim.panda import ARM
from tests.conftest import DATA


@pytest.fixture(scope="module")
def d1() -> BeamTask:
    return BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml")


def _settled(task: BeamTask, seconds: float = 0.5) -> SimWorld:
    world = SimWorld(task)
    for _ in range(round(seconds / world.dt)):
        world.step()
    return world


def _b4_at_its_target(task: BeamTask) -> SimWorld:
    """D1 settled with b4 at its target, the other beams and the pegs at their inputs."""
    world = _settled(task)
    graph = task.graph
    world.set_pose("b4", graph.object_poses[("b4", graph.owned("b4", LocationKind.TARGET))])
    for _ in range(60):
        world.step()
    return world


def test_two_beams_within_a_millimetre_and_a_degree_and_a_half_and_a_peg_within_three_millimetres(d1):
    """A beam at its target and one at its input, and a peg at its input, registered from 4 mm
    and 3 mm off, from one view of each camera. Over eight noise draws a beam's single-view angle
    error ran 0.1 to 1.5°, and the peg, some 50 points at the input, 1.2 to 6.5 mm off; the
    observer averages views and believes a thing moved only when two views agree."""
    with _b4_at_its_target(d1) as world:
        cameras = CellCameras(d1)
        views = cameras.capture(world, np.random.default_rng(1))
        rng = np.random.default_rng(0)
        for name in ("b4", "b5", "peg_c1"):
            points = np.concatenate([view.points(cameras.things.index(name)) for view in views])
            truth = world.pose(name)
            start = truth.shifted(np.array([0.004, -0.003, 0.0])).matrix()
            model = ModelCloud.of(cameras.meshes[name], 0.003, rng)
            fit = register_upright if name.startswith("peg") else register
            estimate = fit(model, points, start, 0.02)
            assert estimate is not None and estimate.fitness > 0.9, name
            d, a = pose_error(Pose.from_matrix(estimate.pose), truth)
            assert d < (0.003 if name.startswith("peg") else 0.001), (name, d)
            if not name.startswith("peg"):
                assert np.degrees(a) < 1.5, (name, np.degrees(a))
                assert 0 < estimate.position_sigma < 0.001 and 0 < estimate.angle_sigma < np.radians(1)


def test_too_few_points_give_no_estimate(d1):
    model = ModelCloud.of(CellCameras(d1).meshes["b4"], 0.003, np.random.default_rng(0))
    assert register(model, np.zeros((5, 3)), np.eye(4)) is None


def test_the_views_segment_the_things_and_the_arm_hides_what_it_stands_over(d1):
    with _settled(d1) as world:
        cameras = CellCameras(d1)
        seen = [sum(len(view.points(i)) for view in cameras.capture(world, np.random.default_rng(0)))
                for i in range(len(cameras.things))]
        assert all(count > 30 for count in seen), dict(zip(cameras.things, seen, strict=True))
        b5 = cameras.things.index("b5")
        grasp = d1.graph.by_name[d1.graph.owned("b5", LocationKind.INPUT)].pose  # the hand picking b5 up
        world.physics.reset_joints(ROBOT, ARM, world.panda.ik_checked(grasp.shifted(np.array([0.0, 0.0, 0.02]))))
        covered = sum(len(view.points(b5)) for view in cameras.capture(world, np.random.default_rng(0)))
        assert covered < seen[b5]


def test_a_knocked_beam_is_believed_moved_once_two_views_agree(d1):
    with _settled(d1) as world:
        poses = CameraPoses(d1, seed=0)
        before = poses.poses(world)["b5"]
        world.set_pose("b5", world.pose("b5").shifted(np.array([0.008, 0.0, 0.0])))
        for _ in range(60):
            world.step()
        first = poses.poses(world)["b5"]
        second = poses.poses(world)["b5"]
        assert pose_error(first, before)[0] < 0.001  # one view elsewhere is not believed yet
        assert abs(float(np.linalg.norm(second.position - before.position)) - 0.008) < 0.001
        assert pose_error(second, world.pose("b5"))[0] < 0.001


def test_the_camera_task_observes_d1_as_the_truth_does(d1):
    with _settled(d1) as world:
        truth = BeamEpisode(BeamCellTask(d1, observation="ground_truth"), world, 0)
        camera = BeamEpisode(BeamCellTask(d1, observation="camera"), world, 0)
        assert camera.observe().fine == truth.observe().fine
        audit = camera.audit()["pose_estimates"]
        assert audit["estimates"] > 0 and audit["beam_position_mm_median"] < 1.0


# Per view, recorded from the beam cell's own camera code before it moved to ``perception.cell_camera``
# (seed 0): the points of each thing, their sum (m, full precision) and a hash of labels and points.
B4_AT_ITS_TARGET = [
    ([1262, 0, 0, 0, 0, 0, 0], (-157.12778472949705, -643.9940191477626, 18.305988938643264), 'f71f0d11916e120d'),
    ([81, 1312, 2590, 41, 42, 45, 43], (1756.9726537780973, 1185.641510039011, 64.92958090397596), '79b4093144ea4bc4'),
    ([1349, 0, 0, 0, 0, 0, 0], (-178.94391039449886, -653.4086900971746, 23.64821761400881), 'df3cd18fdf28799f'),
]
ARM_OVER_B5 = [
    ([0, 0, 0, 0, 0, 0, 0], (0.0, 0.0, 0.0), 'e3b0c44298fc1c14'),
    ([1008, 1045, 2525, 41, 42, 45, 43], (2085.561260902119, 1355.065783699111, 73.08079183072611), '239fc0f7a8e607dc'),
    ([0, 0, 0, 0, 0, 0, 0], (0.0, 0.0, 0.0), 'e3b0c44298fc1c14'),
]


def _fingerprint(views) -> list:
    return [(np.bincount(view.labels, minlength=7).tolist(), tuple(view.world_points.sum(axis=0).tolist()),
             hashlib.sha256(view.labels.astype(np.int64).tobytes() + view.world_points.tobytes()).hexdigest()[:16])
            for view in views]


def test_the_views_are_the_ones_the_cell_cameras_gave_before_they_moved_to_perception(d1):
    """The same points, bit for bit, as the beam cell's camera code gave before the shared module
    took it over: b4 at its target (every camera sees a thing), and the arm over b5."""
    with _b4_at_its_target(d1) as world:
        assert _fingerprint(CellCameras(d1).capture(world, np.random.default_rng(0))) == B4_AT_ITS_TARGET
    with _settled(d1) as world:
        grasp = d1.graph.by_name[d1.graph.owned("b5", LocationKind.INPUT)].pose
        world.physics.reset_joints(ROBOT, ARM, world.panda.ik_checked(grasp.shifted(np.array([0.0, 0.0, 0.02]))))
        assert _fingerprint(CellCameras(d1).capture(world, np.random.default_rng(0))) == ARM_OVER_B5
