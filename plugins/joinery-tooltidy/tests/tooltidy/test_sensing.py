"""The wrist camera's view of the simulated cell: real pybullet poses, real ray casting, D415 noise."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.se3 import Pose
from joinery.skills.sim.panda import ARM

from .test_settings import _read, _section


def put_arm(world, pose: Pose) -> None:
    """Teleport the Panda's joints to the IK solution of the gripper pose ``pose`` (test set-up)."""
    q = world.panda.ik_checked(pose)
    world.physics.reset_joints(world.panda.name, ARM, q)
    world.panda.command(q)


def cell(tooltidy, name: str = "tidy_4", seed: int = 0, scene=None, **changes):
    """The Tool Tidy cell of task ``name`` (keys changed by ``changes``; ``scene``: another layout) and
    its skills' context."""
    settings = _read(tooltidy, {**_section(name), **changes}, f"{name}.yaml")
    world = tooltidy.cell.world.TidyWorld(settings, seed=seed, scene=scene)
    context = tooltidy.skills.context.TidyContext(world, tooltidy.perception.belief.Belief(), world.scene.pockets,
                                                  np.random.default_rng(seed))
    return world, context


@pytest.fixture
def tidy(tooltidy):
    world, context = cell(tooltidy)
    yield world, context
    world.close()


def test_a_view_shows_the_tools_where_the_simulation_has_them(tooltidy, tidy):
    world, context = tidy
    put_arm(world, context.location_pose("view_2"))
    camera = world.wrist_camera()
    view = tooltidy.perception.sensing.capture(world, camera, np.random.default_rng(0))
    assert view.depth.shape == (360, 640) and view.rgb.shape == (360, 640, 3)
    assert view.camera.intrinsics.width == 640 and np.allclose(view.camera.pose, camera.pose)
    assert (view.depth > 0).mean() > 0.99
    points = view.camera.back_project(view.depth)
    table = (view.part == -1) & (view.depth > 0)
    assert abs(float(np.median(points[table][:, 2]))) < 0.001  # the table top is z = 0
    for number, name in enumerate(world.tools):
        seen = (view.part == number) & (view.depth > 0)
        assert seen.sum() > 1000, name
        local = (points[seen] - world.pose(name).position) @ world.pose(name).matrix()[:3, :3]
        low, high = np.percentile(local, [1, 99], axis=0)  # grazing pixels are noisy by centimetres
        extent = np.ptp(world.scene.tools[number].outline, axis=0)
        assert np.all(low[:2] > -extent / 2 - 0.003) and np.all(high[:2] < extent / 2 + 0.003), name
    assert np.array_equal(view.mask, view.part >= 0)


def test_views_are_noisy_and_seeded(tooltidy, tidy):
    world, context = tidy
    put_arm(world, context.location_pose("view_1"))
    capture = tooltidy.perception.sensing.capture
    first, again = (capture(world, world.wrist_camera(), np.random.default_rng(4)) for _ in range(2))
    other = capture(world, world.wrist_camera(), np.random.default_rng(5))
    assert np.array_equal(first.depth, again.depth)
    both = (first.depth > 0) & (other.depth > 0)
    difference = (first.depth - other.depth)[both]
    assert 0.0001 < float(np.std(difference)) < 0.002  # D415 noise at about 0.57 m: a fraction of a mm
    full = capture(world, world.wrist_camera(), np.random.default_rng(4), scale=1.0)
    assert full.depth.shape == (720, 1280)


def test_a_tool_moved_into_its_pocket_is_seen_on_the_board(tooltidy, tidy):
    world, context = tidy
    name = "hammer_1"
    number = list(world.tools).index(name)
    world.set_pose(name, world.pocket_pose(name))
    put_arm(world, context.location_pose("above_board"))
    view = tooltidy.perception.sensing.capture(world, world.wrist_camera(), np.random.default_rng(0))
    seen = (view.part == number) & (view.depth > 0)
    assert seen.sum() > 1000
    points = view.camera.back_project(view.depth)
    floor = (view.part == -1) & (view.depth > 0)
    heights = points[floor][:, 2]
    board = tooltidy.cell.board
    assert np.mean(np.abs(heights - board.FLOOR) < 0.001) > 0.15  # the tray's floor (the table round it too)
    assert np.mean(np.abs(heights - board.FLOOR - board.DEPTH) < 0.001) > 0.03  # its walls' tops
    assert float(np.median(points[seen][:, 2])) > board.FLOOR + 0.005  # it lies on the floor, not the table
