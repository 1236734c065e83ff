"""Physics: the one pybullet facade: bodies by name, pose round trips, separate worlds, closing."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error
from joinery.skills.sim import Physics


def _box(physics: Physics, name: str, pose: Pose, mass: float = 1.0, half: float = 0.05) -> int:
    shape = physics.bullet.createCollisionShape(physics.bullet.GEOM_BOX, halfExtents=[half] * 3)
    return physics.create_body(name, mass, shape, pose=pose)


def _turned(angle: float, axis: tuple[float, float, float], position: tuple[float, float, float]) -> Pose:
    axis_ = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis_[2], axis_[1]], [axis_[2], 0, -axis_[0]], [-axis_[1], axis_[0], 0]])
    rotation = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    return Pose.from_rotation(rotation, position)


def test_bodies_are_kept_by_name_and_uid():
    with Physics() as physics:
        table = physics.load_urdf("table", "plane.urdf", fixed=True)
        box = _box(physics, "box", Pose.translation_only(0, 0, 0.05))
        assert physics.names == ("table", "box")
        assert physics.uid("box") == box and physics.name(box) == "box" and physics.name(table) == "table"
        assert "box" in physics and "ball" not in physics
        assert physics.name(12345) is None
        with pytest.raises(SimulationError, match="ball"):
            physics.uid("ball")
        with pytest.raises(SimulationError, match="box"):
            _box(physics, "box", Pose())


@pytest.mark.parametrize("angle, axis", [(0.0, (0, 0, 1)), (0.7, (1, -2, 0.5)), (math.pi, (1, 1, 0)),
                                         (math.pi, (0, 0, 1))])
def test_pose_round_trip(angle, axis):
    pose = _turned(angle, axis, (0.3, -0.2, 0.5))
    with Physics() as physics:
        _box(physics, "box", Pose())
        physics.set_pose("box", pose)
        d, a = pose_error(physics.pose("box"), pose)
        assert d < 1e-12 and a < 1e-6
        assert np.allclose(physics.position("box"), pose.position)
        v, w = physics.velocity("box")
        assert not v.any() and not w.any()


def test_created_body_starts_at_its_pose_and_falls_under_gravity():
    with Physics(time_step=1 / 240) as physics:
        _box(physics, "box", Pose.translation_only(0, 0, 1.0))
        assert pose_error(physics.pose("box"), Pose.translation_only(0, 0, 1.0))[0] < 1e-12
        physics.step(120)  # half a second of free fall (pybullet damps linear motion a little)
        v, _ = physics.velocity("box")
        assert -4.91 < v[2] < -4.0
        assert 1.0 - 1.23 < physics.position("box")[2] < 1.0 - 1.0


def test_contacts_and_closest_points_are_named_queries():
    with Physics() as physics:
        physics.load_urdf("table", "plane.urdf", fixed=True)
        _box(physics, "box", Pose.translation_only(0, 0, 0.05), mass=2.0)
        _box(physics, "far", Pose.translation_only(1.0, 0, 0.05), mass=0.0)
        physics.step(120)
        contacts = physics.contacts("box", "table")
        assert contacts and all(physics.name(c.body_b) == "table" for c in contacts)
        assert sum(c.normal_force for c in contacts) == pytest.approx(2.0 * 9.81, rel=0.05)
        assert physics.closest("box", "far", 0.5) == []
        near = physics.closest("box", "far", 1.0)
        assert near and min(c.distance for c in near) == pytest.approx(0.9, abs=1e-3)
        physics.set_collision("box", "table", False)
        physics.step(60)
        assert physics.contacts("box", "table") == []


def test_two_facades_in_one_process_do_not_interfere():
    a, b = Physics(), Physics(gravity=(0.0, 0.0, 0.0))
    try:
        _box(a, "box", Pose.translation_only(0, 0, 1.0))
        _box(b, "box", Pose.translation_only(0.5, 0, 1.0))
        _box(b, "other", Pose.translation_only(-0.5, 0, 1.0))
        assert a.names == ("box",) and b.names == ("box", "other")
        a.step(120)
        b.step(120)
        assert a.pose("box").position[2] < 0.95            # fell in its own world
        assert b.pose("box").translation == (0.5, 0.0, 1.0)  # no gravity there
        a.close()
        b.step(10)                                         # the other world goes on
        assert b.pose("other").translation == (-0.5, 0.0, 1.0)
    finally:
        a.close()
        b.close()


def test_close_is_idempotent_and_disconnects():
    physics = Physics()
    _box(physics, "box", Pose())
    assert physics.connected
    physics.close()
    physics.close()
    assert not physics.connected
    with pytest.raises(pybullet.error, match="Not connected"):
        physics.pose("box")
    with Physics() as other:
        assert other.connected
    assert not other.connected
