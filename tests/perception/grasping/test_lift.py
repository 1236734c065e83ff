"""Lift tests in real pybullet: object bodies from true meshes (convex decomposition, mass,
resting on the table), the hand-only Panda URDF, and the lift protocol with the Panda and
the three-finger hand: a grasp that holds, one beside the object, one below the table,
determinism."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pybullet
import pytest
from scipy.spatial import ConvexHull

from joinery.errors import PerceptionError
from joinery.perception.grasping._solids import solid_volume
from joinery.perception.grasping.bodies import load_hand
from joinery.perception.grasping.decomposition import MAX_RATIO, body_file, decompose
from joinery.perception.grasping.grasp import Grasp
from joinery.perception.grasping.hand_spec import load_hand_spec
from joinery.perception.grasping.hand_urdf import hand_urdf
from joinery.perception.grasping.lift import HAND, OBJECT, LiftResult, LiftSettings, LiftWorld, lift_test
from joinery.perception.grasping.mass import mass_properties
from joinery.perception.mesh import Mesh
from joinery.perception.objects import OBJECT_CLASSES, make_instance
from joinery.perception.primitives import lathe, tube
from joinery.se3 import Pose, pose_error
from joinery.skills.sim.physics import Physics


def pose_of(rotation: np.ndarray, translation) -> Pose:
    """The pose of a rotation matrix and a translation (m)."""
    return Pose.from_rotation(rotation, translation)


ORIGIN = Pose()


@pytest.fixture(scope="module", autouse=True)
def cache(tmp_path_factory):
    """Decomposed bodies and hand URDFs go to a fresh cache, not ~/.cache."""
    saved = os.environ.get("JOINERY_CACHE")
    os.environ["JOINERY_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if saved is None:
        del os.environ["JOINERY_CACHE"]
    else:
        os.environ["JOINERY_CACHE"] = saved


@pytest.fixture(scope="module")
def panda():
    return load_hand_spec("panda")


@pytest.fixture(scope="module")
def screwdriver():
    return make_instance("screwdriver", 0)


TOP_DOWN = np.diag([-1.0, 1.0, -1.0])
"""Hand z (the approach) along world -z, fingers closing along world y."""


def _top_down_grasp(instance, hand, shift=(0.0, 0.0, 0.0)) -> Grasp:
    """Across the screwdriver's handle at its middle: the finger pads (0.0584 m from the hand
    to the finger joints, then the pad centre along the finger) at the handle axis height."""
    middle = (instance.keypoint("handle_end") + instance.keypoint("handle_shaft")) / 2
    pad = 0.0584 + hand.primary_point[2]
    return Grasp(hand.name, pose_of(TOP_DOWN, middle + [0, 0, pad] + np.asarray(shift)), 0, 0.65, score=1.0)


@pytest.fixture(scope="module")
def held(screwdriver, panda) -> LiftResult:
    return lift_test(screwdriver, ORIGIN, _top_down_grasp(screwdriver, panda), panda, seed=3)


# -- bodies -------------------------------------------------------------------------
@pytest.mark.parametrize("object_class", OBJECT_CLASSES)
def test_every_class_decomposes_into_nearly_convex_pieces(object_class):
    mesh = make_instance(object_class, 0).mesh
    parts = decompose(mesh)
    solids = int(mesh.solids.max()) + 1
    assert len(parts.methods) == solids and set(parts.solids) == set(range(solids))
    assert "vhacd" not in parts.methods
    hulls = sum(ConvexHull(p).volume for p in parts.pieces)
    assert hulls / solid_volume(mesh.vertices, mesh.triangles) < 1.2


def test_cup_is_split_into_wedges_a_floor_and_handle_segments():
    parts = decompose(make_instance("cup", 0).mesh)
    assert parts.methods == ("sectors", "rings")
    assert parts.solids.count(0) >= 9 and parts.solids.count(1) >= 4
    for points in parts.pieces:     # every piece a solid hull of its own
        assert len(points) >= 4 and ConvexHull(points).volume > 0


def test_a_solid_of_no_known_structure_goes_to_vhacd(tmp_path):
    cup = lathe([(0, 0), (0.03, 0), (0.03, 0.05), (0.025, 0.05), (0.025, 0.005), (0, 0.005)], segments=12)
    order = np.random.default_rng(0).permutation(len(cup.vertices))
    shuffled = Mesh.solid(cup.vertices[order], np.argsort(order)[cup.triangles])
    parts = decompose(shuffled, folder=tmp_path)
    assert parts.methods == ("vhacd",) and len(parts.pieces) >= 3
    assert list(tmp_path.glob("vhacd_*.obj"))


def test_a_gently_arched_tube_is_split_so_that_no_hull_fills_the_space_under_the_arch():
    s = np.linspace(0, 1, 21)
    arch = tube(np.stack([0.16 * s, 0 * s, 0.01 + 0.002 * np.sin(np.pi * s)], axis=1), 0.01)
    volume = solid_volume(arch.vertices, arch.triangles)
    assert ConvexHull(arch.vertices).volume < MAX_RATIO * volume  # the volume test alone passes it
    parts = decompose(arch)
    assert parts.methods == ("rings",) and len(parts.pieces) > 1
    below_the_middle = np.array([[0.08, 0.0, 0.001]])  # under the arch's crown, outside the tube
    for points in parts.pieces:
        hull = ConvexHull(points)
        assert np.any(hull.equations[:, :3] @ below_the_middle[0] + hull.equations[:, 3] > 0)


@pytest.mark.parametrize("axis", [(1, -1, 0.3), (0, 1, -1), (1, 0, 0), (-0.2, 0.5, 1)])
def test_quaternions_of_half_turns_rotate_like_their_matrices(axis):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    half_turn = 2 * np.outer(axis, axis) - np.eye(3)  # how grasp poses flip a finger onto a face
    _, quaternion = Pose.from_rotation(half_turn).to_pybullet()
    matrix = np.array(pybullet.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
    assert np.allclose(matrix, half_turn, atol=1e-9)


def test_body_files_are_cached_by_mesh():
    mesh = make_instance("spoon", 1).mesh
    first, count = body_file(mesh)
    stamp = first.stat().st_mtime_ns
    again, same = body_file(mesh)
    assert again == first and same == count and first.stat().st_mtime_ns == stamp
    assert body_file(make_instance("spoon", 2).mesh)[0] != first


def test_mass_properties_of_a_box_match_the_formula():
    from joinery.perception.primitives import box

    props = mass_properties(box((0.1, 0.2, 0.3), (1, 2, 3)), 6.0)
    assert np.allclose(props.centre, (1, 2, 3))
    expected = 6.0 / 12 * np.array([0.2**2 + 0.3**2, 0.1**2 + 0.3**2, 0.1**2 + 0.2**2])
    assert np.allclose(np.sort(props.moments), np.sort(expected))


def test_cup_body_rests_on_the_table(panda):
    cup = make_instance("cup", 0)
    start = pose_of(np.eye(3), (0.3, -0.1, 0.0))
    with LiftWorld(cup, start, panda, pose_of(np.eye(3), (0, 0, 0.6))) as world:
        shapes = world.physics.bullet.getCollisionShapeData(world.object.uid, -1)
        assert len(shapes) >= 10
        assert world.physics.bullet.getDynamicsInfo(world.object.uid, -1)[0] == pytest.approx(0.3)
        world.drive_hand(pose_of(np.eye(3), (0, 0, 0.6)))
        world.step(240)
        distance, angle = pose_error(world.pose(OBJECT), start)
        assert distance < 0.003 and np.degrees(angle) < 1.0
        assert np.allclose(world.pose(HAND).position, (0, 0, 0.6), atol=0.002)   # the constraint holds the hand up


def test_panda_hand_urdf_keeps_the_hand_links(panda):
    path = hand_urdf(panda)
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    assert sorted(link.get("name") for link in root.iter("link")) == sorted(panda.links)
    assert len(list(root.iter("joint"))) == 3
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(os.path.isabs(m) and os.path.isfile(m) for m in meshes)
    with Physics() as physics:
        hand = load_hand(physics, "hand", panda, ORIGIN)
        assert physics.uid("hand") == hand.uid
        assert set(panda.touch_links) <= set(hand.links) and hand.links[panda.base_link] == -1
        assert len(hand.mimics) == 1 and hand.mimics[0][2] == 1.0


# -- lift tests -------------------------------------------------------------------
def test_top_down_panda_grasp_lifts_and_holds_the_screwdriver(held, screwdriver):
    assert held.stable and held.reason == "held"
    assert 0.08 <= held.lifted <= 0.12
    protocol = LiftSettings()
    phases = protocol.settle + protocol.approach_time + protocol.closing_time + protocol.lift_time + protocol.hold
    assert held.sim_seconds == pytest.approx(phases, abs=0.05)  # every phase ran, the hold to its end
    assert set(held.contacts) == {"panda_leftfinger", "panda_rightfinger"}
    mesh = screwdriver.mesh
    vertex_part = np.zeros(len(mesh.vertices), dtype=int)
    vertex_part[mesh.triangles.ravel()] = np.repeat(mesh.parts, 3)
    handle = mesh.part_names.index("handle")
    for points in held.contacts.values():
        nearest = np.argmin(np.linalg.norm(mesh.vertices[None] - points[:, None], axis=2), axis=1)
        assert np.all(vertex_part[nearest] == handle)
        assert np.all(np.linalg.norm(mesh.vertices[nearest] - points, axis=1) < 0.006)
    left, right = held.contacts["panda_leftfinger"], held.contacts["panda_rightfinger"]
    assert left[:, 1].mean() > 0.005 and right[:, 1].mean() < -0.005    # on opposite sides of the handle


def test_same_seed_gives_the_same_result(held, screwdriver, panda):
    again = lift_test(screwdriver, ORIGIN, _top_down_grasp(screwdriver, panda), panda, seed=3)
    assert (again.stable, again.reason, again.lifted, again.sim_seconds) == \
        (held.stable, held.reason, held.lifted, held.sim_seconds)
    assert again.contacts.keys() == held.contacts.keys()
    for link in held.contacts:
        assert np.array_equal(again.contacts[link], held.contacts[link])


def test_a_grasp_beside_the_object_lifts_nothing(screwdriver, panda):
    # the nearer finger pad (open: 40 mm + the pad's 8.5 mm from the hand's axis) 5 cm out from its side
    beside = screwdriver.mesh.vertices[:, 1].max() + 0.05 + panda.open[0] + panda.primary_point[1]
    result = lift_test(screwdriver, ORIGIN, _top_down_grasp(screwdriver, panda, (0, beside, 0)), panda)
    assert not result.stable and result.reason == "no contact"
    assert abs(result.lifted) < 0.005 and result.contacts == {}


def test_a_grasp_below_the_table_is_refused(screwdriver, panda):
    result = lift_test(screwdriver, ORIGIN, _top_down_grasp(screwdriver, panda, (0, 0, -0.03)), panda)
    assert not result.stable and result.reason == "hand hits the table at the grasp pose"
    assert result.sim_seconds == 0.0


def test_a_grasp_inside_the_object_is_refused(screwdriver, panda):
    grasp = _top_down_grasp(screwdriver, panda)
    inside = replace(grasp, pose=pose_of(np.array([[0, 1.0, 0], [1, 0, 0], [0, 0, -1]]), grasp.pose.position))
    result = lift_test(screwdriver, ORIGIN, inside, panda)   # fingers closing along the handle: in it
    assert not result.stable and result.reason == "hand penetrates the object at the grasp pose"


def test_a_moved_object_is_grasped_where_it_lies(screwdriver, panda):
    yaw = np.array([[0, -1.0, 0], [1, 0, 0], [0, 0, 1]])
    placed = pose_of(yaw, (0.2, 0.1, 0.0))
    grasp = _top_down_grasp(screwdriver, panda)
    moved = replace(grasp, pose=placed @ grasp.pose)
    result = lift_test(screwdriver, placed, moved, panda)
    assert result.stable and result.reason == "held"


def test_three_finger_pinch_lifts_the_cup_from_the_side():
    hand = load_hand_spec("three_finger")
    cup = make_instance("cup", 0)
    # palm facing +x at mid height, 3 cm short of the cup's side; thumb towards -y, fingers +y
    side = pose_of(np.array([[0, 0, 1.0], [0, 1, 0], [-1, 0, 0]]),
                 (cup.keypoint("base_centre")[0] - 0.04 - 0.01 - 0.03, 0.0, 0.04))
    with LiftWorld(cup, ORIGIN, hand, pose_of(np.eye(3), (0, 0, 0.6))) as world:
        thumb, index, middle = world.touch_forces(1)
        assert thumb == pytest.approx(hand.grip_force) and index == pytest.approx(thumb / 2, rel=0.05)
        assert middle == pytest.approx(index, rel=0.05)
    result = lift_test(cup, ORIGIN, Grasp(hand.name, side, 1, 0.3, score=1.0), hand)  # approaches fully open
    assert result.stable and result.reason == "held", result
    assert len(result.contacts) >= 2


def test_misuse_raises(screwdriver, panda):
    grasp = _top_down_grasp(screwdriver, panda)
    with pytest.raises(PerceptionError, match="three_finger"):
        lift_test(screwdriver, ORIGIN, replace(grasp, hand="three_finger"), panda)
    with pytest.raises(PerceptionError, match="eigengrasp 3"):
        lift_test(screwdriver, ORIGIN, replace(grasp, eigengrasp=3), panda)
