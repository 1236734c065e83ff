"""Procedural object families: closed outward solids, resting pose, keypoints and skeletons."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.perception.mesh import Mesh
from joinery.perception.objects import OBJECT_CLASSES, ObjectInstance, make_instance

INDICES = (0, 1, 2, 7)

DIAGONAL = {"screwdriver": (0.15, 0.33), "cup": (0.12, 0.21), "hammer": (0.27, 0.42),
            "spoon": (0.13, 0.22), "brush": (0.17, 0.30), "dustpan": (0.3, 0.52)}
"""Plausible bounding-box diagonals (metres) per class."""


def _instances() -> list[ObjectInstance]:
    return [make_instance(c, i) for c in OBJECT_CLASSES for i in INDICES]


INSTANCES = _instances()
IDS = [f"{o.object_class}-{o.index}" for o in INSTANCES]


@pytest.mark.parametrize("obj", INSTANCES, ids=IDS)
def test_resting_pose(obj: ObjectInstance) -> None:
    low, high = obj.mesh.bounds()
    assert len(obj.mesh.triangles) > 0
    assert abs(low[2]) < 1e-9
    np.testing.assert_allclose((low[:2] + high[:2]) / 2, 0, atol=1e-9)
    assert np.isfinite(obj.mesh.vertices).all()
    assert (obj.mesh.triangle_areas() > 0).all()


@pytest.mark.parametrize("obj", INSTANCES, ids=IDS)
def test_solids_closed_and_outward(obj: ObjectInstance) -> None:
    mesh = obj.mesh
    for solid in np.unique(mesh.solids):
        triangles = mesh.triangles[mesh.solids == solid]
        directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
        undirected, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
        assert (counts == 2).all(), f"solid {solid}: {len(undirected[counts != 2])} open edges"
        assert len(np.unique(directed, axis=0)) == len(directed), f"solid {solid}: inconsistent winding"
        a, b, c = (mesh.vertices[triangles[:, k]] for k in range(3))
        assert np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6 > 0, f"solid {solid} is inside out"


@pytest.mark.parametrize("obj", INSTANCES, ids=IDS)
def test_parts_keypoints_and_skeleton(obj: ObjectInstance) -> None:
    mesh = obj.mesh
    assert len(mesh.part_names) >= 2 and set(np.unique(mesh.parts)) == set(range(len(mesh.part_names)))
    assert obj.colours.shape == (len(mesh.part_names), 3)
    assert ((obj.colours >= 0) & (obj.colours <= 1)).all()
    assert obj.keypoints.shape == (len(obj.keypoint_names), 3)
    assert len(set(obj.keypoint_names)) == len(obj.keypoint_names)
    assert len(obj.links) == len(obj.link_parts) > 0
    for (a, b), part in zip(obj.links, obj.link_parts, strict=True):
        assert 0 <= a < len(obj.keypoints) and 0 <= b < len(obj.keypoints) and a != b
        assert part in mesh.part_names
    distances = np.linalg.norm(obj.keypoints[:, None] - obj.keypoints[None], axis=2)
    assert distances[~np.eye(len(distances), dtype=bool)].min() > 0.005   # distinguishable
    low, high = mesh.bounds()
    assert ((obj.keypoints >= low - 0.005) & (obj.keypoints <= high + 0.005)).all()
    for name, point in zip(obj.keypoint_names, obj.keypoints, strict=True):
        np.testing.assert_array_equal(obj.keypoint(name), point)


@pytest.mark.parametrize("obj", INSTANCES, ids=IDS)
def test_realistic_size(obj: ObjectInstance) -> None:
    low, high = DIAGONAL[obj.object_class]
    assert low < obj.mesh.diagonal() < high
    assert len(obj.mesh.triangles) < 5000


def test_skeleton_spans_the_long_axis() -> None:
    for name, first, last in [("screwdriver", "handle_end", "shaft_tip"), ("spoon", "handle_end", "bowl_tip"),
                              ("brush", "handle_end", "head_tip"), ("dustpan", "handle_end", "pan_front")]:
        for index in INDICES:
            obj = make_instance(name, index)
            low, high = obj.mesh.bounds()
            span = obj.keypoint(last)[0] - obj.keypoint(first)[0]
            assert span == pytest.approx(high[0] - low[0], abs=0.005), (name, index)


def test_cup_keypoints() -> None:
    for index in INDICES:
        cup = make_instance("cup", index)
        low, high = cup.mesh.bounds()
        assert cup.keypoint("base_centre")[2] == pytest.approx(0, abs=1e-9)
        assert cup.keypoint("rim_centre")[2] == pytest.approx(high[2])
        top, bottom, outer = (cup.keypoint(n) for n in ("handle_top", "handle_bottom", "handle_outer"))
        assert top[2] > outer[2] > bottom[2]
        assert outer[0] > max(top[0], bottom[0]) > cup.keypoint("rim_centre")[0]


def test_deterministic_and_varied() -> None:
    for name in OBJECT_CLASSES:
        first, again = make_instance(name, 0), make_instance(name, 0)
        np.testing.assert_array_equal(first.mesh.vertices, again.mesh.vertices)
        np.testing.assert_array_equal(first.keypoints, again.keypoints)
        np.testing.assert_array_equal(first.colours, again.colours)
        assert first.keypoint_names == again.keypoint_names and first.links == again.links
        for index in (1, 2, 3):
            other = make_instance(name, index)
            assert other.keypoint_names == first.keypoint_names
            assert abs(other.mesh.diagonal() - first.mesh.diagonal()) > 1e-4, (name, index)
            assert not np.allclose(other.keypoints, first.keypoints)


def test_bad_input() -> None:
    with pytest.raises(PerceptionError, match="teapot.*screwdriver"):
        make_instance("teapot", 0)
    with pytest.raises(PerceptionError, match="-1"):
        make_instance("cup", -1)
    with pytest.raises(PerceptionError, match="nose.*rim_centre"):
        make_instance("cup", 0).keypoint("nose")


def test_joined_meshes_keep_each_mesh_s_parts_and_solids() -> None:
    a, b = make_instance("hammer", 1000).mesh, make_instance("cup", 1000).mesh
    joined = Mesh.joined([a, b])
    assert joined.part_names == a.part_names + b.part_names
    assert len(joined.vertices) == len(a.vertices) + len(b.vertices)
    second = joined.parts >= len(a.part_names)
    assert np.array_equal(joined.triangles[second] - len(a.vertices), b.triangles)
    assert np.array_equal(joined.parts[second] - len(a.part_names), b.parts)
    assert joined.solids[second].min() == a.solids.max() + 1
