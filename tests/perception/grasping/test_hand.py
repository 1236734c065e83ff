"""Hands from URDF: parsing, forward kinematics against hand-computed transforms and pybullet,
point-inside tests of every shape kind, closing on known objects, errors."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from joinery.errors import ConfigError, PerceptionError
from joinery.perception.grasping.hand import Hand
from joinery.perception.grasping.hand_spec import HANDS
from joinery.skills.sim.physics import Physics


@pytest.fixture(scope="module")
def panda() -> Hand:
    return Hand.load("panda")


@pytest.fixture(scope="module")
def three() -> Hand:
    return Hand.load("three_finger")


def _pose(xyz=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = np.eye(3) if rotation is None else rotation, xyz
    return pose


CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)) + "f 1 2 3\n"

SHAPES_URDF = """<robot name="shapes">
  <link name="base"/>
  <link name="boxy"><collision><origin xyz="0.1 0 0" rpy="0 0 {yaw}"/>
    <geometry><box size="0.04 0.02 0.01"/></geometry></collision></link>
  <link name="tube"><collision><origin xyz="0 0 0" rpy="{half_pi} 0 0"/>
    <geometry><cylinder radius="0.01" length="0.06"/></geometry></collision></link>
  <link name="ball"><collision><origin xyz="0 0 0.02"/>
    <geometry><sphere radius="0.015"/></geometry></collision></link>
  <link name="pill"><collision><geometry><capsule radius="0.01" length="0.04"/></geometry></collision></link>
  <link name="hull"><collision><origin xyz="0 0 0.5"/>
    <geometry><mesh filename="package://meshes/cube.obj" scale="0.01 0.02 0.03"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="boxy"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-0.1" upper="0.1" effort="1" velocity="1"/></joint>
  <joint name="turn" type="revolute"><parent link="boxy"/><child link="tube"/>
    <origin xyz="0.05 0 0" rpy="0.3 -0.2 0.7"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="spin" type="continuous"><parent link="tube"/><child link="ball"/><axis xyz="1 1 0"/></joint>
  <joint name="pill_fixed" type="fixed"><parent link="base"/><child link="pill"/></joint>
  <joint name="hull_fixed" type="fixed"><parent link="base"/><child link="hull"/></joint>
  <joint name="tip_fixed" type="fixed"><parent link="ball"/><child link="tip"/><origin xyz="0 0 0.03"/></joint>
</robot>
"""

SHAPES_YAML = """name: shapes
urdf: shapes.urdf
base_link: base
joints: [slide, turn, spin]
touch_links: [boxy, ball]
primary_link: ball
primary_contact: {point: [0, 0, 0.035], normal: [0, 0, 1]}
approach: [0, 0, 1]
open: [0, 0, 0]
eigengrasps:
  - [0.05, 1.0, 0.5]
"""


def _write_hand(folder: Path, urdf: str = SHAPES_URDF, yaml: str = SHAPES_YAML) -> Path:
    (folder / "meshes").mkdir(exist_ok=True)
    (folder / "meshes" / "cube.obj").write_text(CUBE_OBJ)
    (folder / "shapes.urdf").write_text(urdf.replace("{yaw}", str(np.pi / 2)).replace("{half_pi}", str(np.pi / 2)))
    path = folder / "shapes.yaml"
    path.write_text(yaml)
    return path


@pytest.fixture
def shapes(tmp_path: Path) -> Hand:
    return Hand.load(_write_hand(tmp_path))


# ------------------------------------------------------------------ parsing


def test_panda_hand_is_the_hand_links_of_the_arm_urdf(panda):
    assert panda.links == ("panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget")
    assert panda.collision_links == ("panda_hand", "panda_leftfinger", "panda_rightfinger")
    np.testing.assert_array_equal(panda.limits, [[0.0, 0.04], [0.0, 0.04]])
    finger = panda.link_vertices("panda_leftfinger")  # the convex hull of finger.obj
    np.testing.assert_allclose(finger.min(axis=0), [-0.0105, -0.0001, 0.0001], atol=2e-4)
    np.testing.assert_allclose(finger.max(axis=0), [0.0105, 0.0264, 0.0538], atol=2e-4)
    assert panda.link_vertices("panda_grasptarget").shape == (0, 3)


def test_three_finger_urdf_is_parsed(three):
    assert three.links[0] == "palm" and len(three.links) == 7
    assert three.collision_links == three.links
    np.testing.assert_array_equal(three.limits, [[-0.5, 1.6], [0.0, 1.5]] * 3)
    palm = three.link_vertices("palm")
    np.testing.assert_allclose(palm.max(axis=0) - palm.min(axis=0), [0.08, 0.08, 0.02])
    assert three.spec.closing_steps == 40 and len(three.spec.eigengrasps) == 2


def test_three_finger_urdf_loads_in_pybullet_with_the_same_kinematics(three):
    _same_as_pybullet(three, base="palm", seed=1)


def test_panda_hand_matches_pybullet_forward_kinematics(panda):
    _same_as_pybullet(panda, base="panda_hand", seed=2)


def _same_as_pybullet(hand: Hand, base: str, seed: int) -> None:
    with Physics() as physics:
        physics.load_urdf("hand", str(hand.spec.urdf))
        bullet, body = physics.bullet, physics.uid("hand")
        infos = [bullet.getJointInfo(body, j) for j in range(bullet.getNumJoints(body))]
        index = {info[12].decode(): j for j, info in enumerate(infos)}
        joint_index = {info[1].decode(): j for j, info in enumerate(infos)}
        for info in infos:
            if info[2] != bullet.JOINT_FIXED:
                assert info[10] > 0 and info[11] > 0  # effort and velocity limits
        rng = np.random.default_rng(seed)
        q = rng.uniform(hand.limits[:, 0], hand.limits[:, 1])
        physics.reset_joints("hand", [joint_index[name] for name in hand.spec.joints], q)

        def frame(link: str) -> np.ndarray:
            pose = physics.pose("hand") if link not in index else physics.link_pose("hand", index[link])
            return pose.matrix()

        ours = hand.link_poses(q)
        for link in hand.links:
            theirs = np.linalg.inv(frame(base)) @ frame(link)
            np.testing.assert_allclose(ours[link], theirs, atol=1e-6, err_msg=link)


# ------------------------------------------------------------------ kinematics


def test_panda_fingers_slide_along_plus_and_minus_y_from_z_0_0584(panda):
    poses = panda.link_poses([0.03, 0.01])
    np.testing.assert_allclose(poses["panda_leftfinger"], _pose([0, 0.03, 0.0584]))
    np.testing.assert_allclose(poses["panda_rightfinger"], _pose([0, -0.01, 0.0584]))
    np.testing.assert_allclose(poses["panda_grasptarget"], _pose([0, 0, 0.105]))
    np.testing.assert_allclose(poses["panda_hand"], np.eye(4))


def test_a_revolute_joint_rotates_the_child_as_hand_computed(three):
    angle = 0.7
    q = np.zeros(6)
    q[0], q[2] = angle, angle
    poses = three.link_poses(q)
    # thumb: axis -x flexes towards +y; index: axis +x flexes towards -y; distal joints 50 mm up the finger
    np.testing.assert_allclose(poses["thumb_distal"][:3, 3],
                               [0, -0.03 + 0.05 * np.sin(angle), 0.01 + 0.05 * np.cos(angle)], atol=1e-12)
    np.testing.assert_allclose(poses["index_distal"][:3, 3],
                               [0.022, 0.03 - 0.05 * np.sin(angle), 0.01 + 0.05 * np.cos(angle)], atol=1e-12)
    np.testing.assert_allclose(poses["middle_distal"][:3, 3], [-0.022, 0.03, 0.06], atol=1e-12)
    np.testing.assert_allclose(poses["thumb_proximal"][:3, :3], Rotation.from_rotvec([-angle, 0, 0]).as_matrix())


def test_origins_rpy_and_axes_compose_as_urdf_says(shapes):
    q = np.array([0.02, 0.4, -1.1])
    poses = shapes.link_poses(q)
    boxy = _pose([0, 0, 0.12])
    tube = boxy @ _pose([0.05, 0, 0], Rotation.from_euler("xyz", [0.3, -0.2, 0.7]).as_matrix()) \
        @ _pose(rotation=Rotation.from_rotvec([0, 0, 0.4]).as_matrix())
    ball = tube @ _pose(rotation=Rotation.from_rotvec(-1.1 * np.array([1, 1, 0]) / np.sqrt(2)).as_matrix())
    np.testing.assert_allclose(poses["boxy"], boxy, atol=1e-12)
    np.testing.assert_allclose(poses["tube"], tube, atol=1e-12)
    np.testing.assert_allclose(poses["ball"], ball, atol=1e-12)
    np.testing.assert_allclose(poses["tip"], ball @ _pose([0, 0, 0.03]), atol=1e-12)
    np.testing.assert_allclose(shapes.limits, [[-0.1, 0.1], [-3, 3], [-np.inf, np.inf]])


@pytest.mark.parametrize("name", ["panda", "three_finger"])
def test_batched_forward_kinematics_equals_single(name):
    hand = Hand.load(name)
    q = np.random.default_rng(3).uniform(hand.limits[:, 0], hand.limits[:, 1], size=(7, len(hand.spec.joints)))
    batch = hand.link_poses_batch(q)
    for row, configuration in enumerate(q):
        for link, pose in hand.link_poses(configuration).items():
            np.testing.assert_allclose(batch[link][row], pose, atol=1e-14)
    points, normals = hand.primary_contact(q)
    assert points.shape == normals.shape == (7, 3)
    np.testing.assert_allclose(points[4], hand.primary_contact(q[4])[0])


def test_joint_positions_follow_the_eigengrasp_within_the_limits(three):
    q = three.joint_positions(0, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(q[0], three.spec.open)
    np.testing.assert_allclose(q[1], [0.45, 0.6] * 3)
    assert q.shape == (3, 6)
    over = three.joint_positions(0, 2.0)  # past the end: clipped to the upper limits
    np.testing.assert_allclose(over, [1.6, 1.5] * 3)
    with pytest.raises(PerceptionError, match="2 eigengrasp"):
        three.joint_positions(2, 0.5)


# ------------------------------------------------------------------ inside tests


def test_points_inside_a_rotated_box(shapes):
    pose = shapes.link_poses(np.zeros(3))["boxy"]  # box 40 x 20 x 10 mm turned 90° about z, at x = 0.1
    local = np.array([[0.1, 0.0, 0.0], [0.1 + 0.0099, 0.0199, 0.0049], [0.1 + 0.011, 0, 0], [0.1, 0.019, 0],
                      [0.1, 0.021, 0], [0.1, 0, 0.0051]])
    points = local + pose[:3, 3]
    assert shapes.touching("boxy", points, pose[None])[0].tolist() == [True, True, False, True, False, False]
    assert shapes.touching("boxy", points, pose[None], margin=0.0015)[0].tolist() == [True] * 6


def test_points_inside_a_cylinder_along_its_z_axis(shapes):
    pose = shapes.link_poses(np.zeros(3))["tube"]  # the cylinder is turned onto the link's -y axis
    axis, across = pose[:3, :3] @ [0, -1, 0], pose[:3, :3] @ [1, 0, 0]
    centre = pose[:3, 3]
    points = centre + np.array([0.029 * axis, 0.031 * axis, 0.0099 * across, 0.0101 * across,
                                0.029 * axis + 0.0099 * across, 0.029 * axis + 0.009 * across + 0.005 * axis])
    assert shapes.touching("tube", points[:1], pose[None]).any()
    assert shapes.touching("tube", points, pose[None])[0].tolist() == [True, False, True, False, True, False]


def test_points_inside_a_sphere_and_a_capsule(shapes):
    poses = shapes.link_poses(np.array([0.0, 0.3, 0.9]))
    centre = poses["ball"][:3, :3] @ [0, 0, 0.02] + poses["ball"][:3, 3]
    direction = np.array([1.0, 2.0, -2.0]) / 3
    points = centre + np.outer([0.0, 0.0149, 0.0151], direction)
    assert shapes.touching("ball", points, poses["ball"][None])[0].tolist() == [True, True, False]
    pill = shapes.link_poses(np.zeros(3))["pill"][None]  # on the base: segment z in ±20 mm, radius 10 mm
    points = np.array([[0, 0, 0.0299], [0, 0, 0.0301], [0.0099, 0, 0.02], [0.007, 0.007, -0.02], [0.0101, 0, 0]])
    assert shapes.touching("pill", points, pill)[0].tolist() == [True, False, True, True, False]


def test_points_inside_a_scaled_mesh_hull(shapes):
    pose = shapes.link_poses(np.zeros(3))["hull"]  # a cube ±1 scaled to ±10, ±20, ±30 mm at z = 0.5
    points = np.array([[0, 0, 0.5], [0.0099, 0.0199, 0.5299], [0.0101, 0, 0.5], [0, 0.0201, 0.5], [0, 0, 0.531]])
    assert shapes.touching("hull", points, pose[None])[0].tolist() == [True, True, False, False, False]
    np.testing.assert_allclose(np.abs(shapes.link_vertices("hull") - [0, 0, 0.5]), [[0.01, 0.02, 0.03]] * 8)


def test_touching_takes_one_cloud_per_pose(panda):
    poses = panda.link_poses_batch(panda.joint_positions(0, np.array([0.0, 1.0])))["panda_leftfinger"]
    pad = np.array([0.0, 0.0, 0.1034])
    clouds = np.stack([pad[None] + [0, 0.0401, 0], pad[None] + [0, 0.0001, 0]])  # (S, N, 3)
    assert panda.touching("panda_leftfinger", clouds, poses).tolist() == [[True], [True]]
    assert panda.touching("panda_leftfinger", clouds[::-1], poses).tolist() == [[False], [False]]


# ------------------------------------------------------------------ the Panda's pads


def test_panda_pad_lies_on_the_inner_face_of_the_finger(panda):
    point, normal = panda.primary_contact(panda.spec.open)
    np.testing.assert_allclose(point, [0.0, 0.04, 0.0584 + 0.045])
    np.testing.assert_allclose(normal, [0, -1, 0])
    pose = panda.link_poses(panda.spec.open)["panda_leftfinger"]
    # the pad point is on the hull's boundary: 1 mm into the finger is inside, 1 mm out along the normal is not
    assert panda.touching("panda_leftfinger", (point - 0.001 * normal)[None], pose[None]).any()
    assert not panda.touching("panda_leftfinger", (point + 0.001 * normal)[None], pose[None]).any()
    assert panda.touching("panda_leftfinger", point[None], pose[None], margin=2e-4).any()


def test_panda_pads_close_towards_each_other_along_the_eigengrasp(panda):
    amplitudes = np.linspace(0, 1, panda.spec.closing_steps + 1)
    q = panda.joint_positions(0, amplitudes)
    left, _ = panda.primary_contact(q)
    poses = panda.link_poses_batch(q)["panda_rightfinger"]
    right = poses[:, :3, :3] @ np.diag([-1.0, -1.0, 1.0]) @ panda.spec.primary_point + poses[:, :3, 3]  # mirrored pad
    gap = left[:, 1] - right[:, 1]
    np.testing.assert_allclose(gap, 0.08 * (1 - amplitudes), atol=1e-12)  # 80 mm open, touching at a = 1
    assert np.all(np.diff(gap) < 0)
    np.testing.assert_allclose(left[:, [0, 2]], np.tile([0, 0.1034], (len(q), 1)))


def _box_surface(size, centre, spacing=0.002) -> np.ndarray:
    """Points on the surface of an axis-aligned box (size and centre in m)."""
    half = np.asarray(size) / 2
    axes = [np.arange(-h, h + 1e-9, spacing) for h in half]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    on_face = np.any(np.isclose(np.abs(grid), half, atol=spacing / 2), axis=1)
    surface = grid[on_face]
    for axis in range(3):  # snap face points exactly onto the faces
        near = np.isclose(np.abs(surface[:, axis]), half[axis], atol=spacing / 2)
        surface[near, axis] = np.sign(surface[near, axis]) * half[axis]
    return surface + centre


def test_panda_closing_detects_a_30_mm_box_when_the_pad_reaches_it(panda):
    box = _box_surface([0.02, 0.03, 0.03], [0, 0, 0.1034])  # 30 mm across the fingers
    amplitudes = np.linspace(0, 1, panda.spec.closing_steps + 1)
    poses = panda.link_poses_batch(panda.joint_positions(0, amplitudes))
    right = panda.touching("panda_rightfinger", box, poses["panda_rightfinger"])
    step = int(np.argmax(right.any(axis=1)))
    reached = (0.04 - 0.015) / 0.04  # the pad at y = -q reaches the face y = -0.015 at q = 15 mm
    assert abs(amplitudes[step] - reached) <= 1 / panda.spec.closing_steps
    assert not right[:step].any()
    touched = box[right[step]]
    np.testing.assert_allclose(touched[:, 1], -0.015, atol=1e-3)  # the face towards the right finger
    left = panda.touching("panda_leftfinger", box, poses["panda_leftfinger"])
    assert np.argmax(left.any(axis=1)) == step and np.all(box[left[step], 1] > 0.014)


# ------------------------------------------------------------------ the three-finger hand


@pytest.mark.parametrize("eigengrasp", [0, 1])
def test_three_finger_hand_closes_around_a_cylinder(three, eigengrasp):
    angles = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    radius, centre = 0.025, np.array([0, 0, 0.07])  # a 50 mm cylinder along x, across the fingers
    cloud = np.array([[x, radius * np.cos(a), radius * np.sin(a)] for x in np.linspace(-0.04, 0.04, 21)
                      for a in angles]) + centre
    amplitudes = np.linspace(0, 1, three.spec.closing_steps + 1)
    poses = three.link_poses_batch(three.joint_positions(eigengrasp, amplitudes))
    first = {}
    for link in three.spec.touch_links:
        inside = three.touching(link, cloud, poses[link])
        assert inside.any(), link
        first[link] = int(np.argmax(inside.any(axis=1)))
        assert 0 < first[link] < three.spec.closing_steps
        side = cloud[inside[first[link]], 1]
        assert np.all(side < 0) if link == "thumb_distal" else np.all(side > 0)  # each finger on its own side
    assert len(set(first.values())) == 1  # symmetric hand, centred cylinder: all three at once
    assert not three.touching("palm", cloud, poses["palm"][:1]).any()


# ------------------------------------------------------------------ extent


@pytest.mark.parametrize("name", ["panda", "three_finger"])
def test_reach_holds_every_link_at_every_amplitude(name):
    hand = Hand.load(name)
    reach = hand.reach()
    for eigengrasp in range(len(hand.spec.eigengrasps)):
        q = hand.joint_positions(eigengrasp, np.linspace(0, 1, 17))
        poses = hand.link_poses_batch(q)
        pads, _ = hand.primary_contact(q)
        for link in hand.collision_links:
            vertices = np.einsum("sij,vj->svi", poses[link][:, :3, :3], hand.link_vertices(link)) \
                + poses[link][:, None, :3, 3]
            assert np.linalg.norm(vertices - pads[0], axis=2).max() <= reach + 1e-9
            assert np.linalg.norm(vertices - pads[:, None], axis=2).max() <= reach + 1e-9
    assert reach < 0.25


def test_lowest_z_of_the_collision_shapes(panda, three):
    assert panda.lowest_z(np.eye(4), panda.spec.open) == pytest.approx(-0.0259, abs=1e-4)  # hand.obj's bottom
    assert three.lowest_z(_pose([0, 0, 0.3]), three.spec.open) == pytest.approx(0.29)  # the palm's bottom face
    down = _pose([0, 0, 0.3], Rotation.from_rotvec([np.pi, 0, 0]).as_matrix())  # fingers pointing down
    q = np.zeros(6)
    assert three.lowest_z(down, q) == pytest.approx(0.3 - 0.01 - 0.05 - 0.04)
    tilted = _pose([0, 0, 0.3], Rotation.from_rotvec([0, np.pi / 2, 0]).as_matrix())  # palm on its side
    assert three.lowest_z(tilted, q) == pytest.approx(0.3 - 0.04)


# ------------------------------------------------------------------ errors


def test_unknown_hand_name():
    with pytest.raises(PerceptionError, match=r"unknown hand 'robotiq'.*panda.*three_finger"):
        Hand.load("robotiq")


def test_hand_file_without_touch_links(tmp_path):
    path = _write_hand(tmp_path, yaml=SHAPES_YAML.replace("touch_links: [boxy, ball]\n", ""))
    with pytest.raises(ConfigError, match=r"shapes.yaml: 1 problem\(s\):\n  - key touch_links is missing"):
        Hand.load(path)


def test_eigengrasp_of_the_wrong_length(tmp_path):
    path = _write_hand(tmp_path, yaml=SHAPES_YAML.replace("[0.05, 1.0, 0.5]", "[0.05, 1.0]"))
    with pytest.raises(ConfigError, match=r"key eigengrasps\[0\]: expected a non-zero value for each of the 3 joints"):
        Hand.load(path)


def test_touch_link_missing_from_the_urdf(tmp_path):
    path = _write_hand(tmp_path, yaml=SHAPES_YAML.replace("[boxy, ball]", "[boxy, ball, thumb]"))
    with pytest.raises(ConfigError, match=r"shapes.urdf: 1 problem\(s\):\n  - touch link 'thumb' of hand 'shapes' "
                                          r"is not a link"):
        Hand.load(path)


@pytest.mark.parametrize("change, message", [
    (("[slide, turn, spin]", "[slide, turn, twist]"), r"joint 'twist' of hand 'shapes' is not a joint of the URDF"),
    (("[boxy, ball]", "[boxy, ball, tip]"), r"touch link 'tip' of hand 'shapes' has no collision geometry"),
    (("base_link: base", "base_link: palm"), r"base_link 'palm' of hand 'shapes' is not a link"),
])
def test_hand_file_that_does_not_fit_its_urdf(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message):
        Hand.load(_write_hand(tmp_path, yaml=SHAPES_YAML.replace(*change)))


@pytest.mark.parametrize("change, message", [
    (("<robot name=\"shapes\">", "<robot name=\"shapes\""), r"shapes.urdf: 1 problem.*\n  - cannot parse the URDF"),
    (("<sphere radius=\"0.015\"/>", "<cone radius=\"0.015\"/>"),
     r"shapes.urdf: 1 problem.*\n  - <link name='ball'> <collision> 0 <cone>: unsupported collision geometry"),
    (("package://meshes/cube.obj", "package://meshes/missing.obj"),
     r"<link name='hull'> <collision> 0 <mesh>: mesh 'package://meshes/missing.obj' not found"),
    (("<box size=\"0.04 0.02 0.01\"/>", "<box size=\"0.04 0.02\"/>"),
     r"<link name='boxy'> .*size='0.04 0.02' is not 3"),
    (("<box size=\"0.04 0.02 0.01\"/>", "<box size=\"0.04 -0.02 0.01\"/>"),
     r"<link name='boxy'> .*size='0.04 -0.02 0.01': expected positive numbers"),
    (("<sphere radius=\"0.015\"/>", "<sphere radius=\"nan\"/>"), r"<link name='ball'> .*radius='nan' is not 1"),
    (("radius=\"0.01\" length=\"0.06\"", "radius=\"0\" length=\"0.06\""),
     r"<link name='tube'> .*radius='0': expected positive numbers"),
    (("lower=\"-3\" upper=\"3\"", "lower=\"3\" upper=\"-3\""),
     r"<joint name='turn'> <limit>: lower 3 is above upper -3"),
    (("scale=\"0.01 0.02 0.03\"", "scale=\"0.01 0 0.03\""), r"<link name='hull'> .*a zero scale flattens the mesh"),
    (("<child link=\"pill\"/>", "<child/>"), r"<joint name='pill_fixed'>: needs a <parent link=...> and a <child"),
    (("package://meshes/cube.obj", "package://meshes/cube.dae"), r"mesh 'package://meshes/cube.dae': "
                                                                  r"unsupported mesh format '.dae'"),
])
def test_broken_urdf(tmp_path, change, message):
    if "cube.dae" in change[1]:
        (tmp_path / "meshes").mkdir()
        (tmp_path / "meshes" / "cube.dae").write_text("<COLLADA/>")
    with pytest.raises(ConfigError, match=message):
        Hand.load(_write_hand(tmp_path, urdf=SHAPES_URDF.replace(*change)))


@pytest.mark.parametrize("name, content, message", [
    ("cube.stl", b"\0" * 80 + (1000).to_bytes(4, "little") + b"\0" * 50,
     r"binary STL cut short: its header and 1000 triangle\(s\) need 50084 bytes, the file has 134"),
    ("cube.stl", b"", r"binary STL cut short: .* the file has 0"),
    ("cube.stl", b"solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 a\n", r"cannot read the mesh's vertices"),
    ("cube.obj", b"# no vertices\n", r"no vertices"),
    ("cube.obj", b"v 0 0 0\nv 1 inf 0\n", r"vertices that are not finite"),
])
def test_broken_mesh_file(tmp_path, name, content, message):
    path = _write_hand(tmp_path, urdf=SHAPES_URDF.replace("package://meshes/cube.obj", f"package://meshes/{name}"))
    (tmp_path / "meshes" / name).write_bytes(content)
    with pytest.raises(ConfigError, match=r"shapes.urdf: 1 problem.*\n  - <link name='hull'> <collision> 0 <mesh>: "
                                          rf"mesh 'package://meshes/{name}': " + message):
        Hand.load(path)


@pytest.mark.parametrize("value", ["hands/panda", "panda.txt"])
def test_a_hand_path_that_is_no_yaml_file(value):
    with pytest.raises(ConfigError, match=r"expected a hand file \(.yaml or .yml\)"):
        Hand.load(value)


def test_missing_urdf(tmp_path):
    path = _write_hand(tmp_path)
    (tmp_path / "shapes.urdf").unlink()
    with pytest.raises(ConfigError, match=r"key urdf: file not found: .*shapes.urdf"):
        Hand.load(path)


def test_shipped_hand_files_all_load():
    paths = sorted(HANDS.glob("*.yaml"))
    assert len(paths) >= 2  # the Panda and our three-finger hand
    for path in paths:
        hand = Hand.load(path)
        assert hand.spec.primary_link in hand.collision_links


def test_hand_file_without_eigengrasps(tmp_path):
    path = _write_hand(tmp_path, yaml=SHAPES_YAML.split("eigengrasps:")[0])
    with pytest.raises(ConfigError, match=r"key eigengrasps is missing"):
        Hand.load(path)


def test_spec_without_touch_links_or_eigengrasps(shapes):
    for change, message in (({"touch_links": ()}, "no touch links"), ({"eigengrasps": ()}, "no eigengrasps")):
        with pytest.raises(PerceptionError, match=message):
            Hand.from_spec(replace(shapes.spec, **change))


TUBE_URDF = """<robot name="tube">
  <link name="base"><collision><origin rpy="0.5 0 0"/><geometry><cylinder radius="0.01" length="0.06"/></geometry>
  </collision></link>
  <link name="tip"><collision><geometry><sphere radius="0.005"/></geometry></collision></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_lowest_z_and_reach_of_a_tilted_cylinder(tmp_path):
    yaml = (SHAPES_YAML.replace("[slide, turn, spin]", "[slide]").replace("[boxy, ball]", "[tip]")
            .replace("primary_link: ball", "primary_link: tip").replace("[0, 0, 0]", "[0]")
            .replace("[0, 0, 0.035]", "[0, 0, 0]").replace("[0.05, 1.0, 0.5]", "[0.1]"))
    hand = Hand.load(_write_hand(tmp_path, urdf=TUBE_URDF, yaml=yaml))
    assert hand.lowest_z(np.eye(4), [0.0]) == pytest.approx(-(0.03 * np.cos(0.5) + 0.01 * np.sin(0.5)))
    assert hand.lowest_z(_pose([0, 0, 1]), [0.1]) == pytest.approx(1 - (0.03 * np.cos(0.5) + 0.01 * np.sin(0.5)))
    # farthest: the far rim of the cylinder from the pad slid out to z = 0.1 (the base following the pad),
    # 0.1 cos 0.5 + 0.03 along the cylinder's axis and 0.1 sin 0.5 + 0.01 across it
    assert hand.reach() == pytest.approx(np.hypot(0.1 * np.cos(0.5) + 0.03, 0.1 * np.sin(0.5) + 0.01))
    rim = hand.link_vertices("base")
    np.testing.assert_allclose(np.linalg.norm(rim, axis=1), np.hypot(0.03, 0.01))
