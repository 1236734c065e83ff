"""Target geometry: beams chained from the base, checked by hand on D1 and D2."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.domains.beams.model.geometry import solve_geometry
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset
from joinery.errors import GeometryError
from tests.conftest import DATA, PLANNABLE_RAMP, RAMP

# hole positions along the beams (mm), from the part offsets
B7_J2, B7_J5 = 126.2, 493.6  # 23.2 + 70 + 33.0; the base rail's last hole
B8_J4 = 367.4
B4_SPAN = 292.4  # 8.6 + 120 + 17.6 + 17.6 + 120 + 8.6


@pytest.fixture(scope="module")
def beams():
    return load_beamset(DATA / "ramp_beams.xml")


@pytest.fixture(scope="module")
def d1(beams):
    assembly = load_assembly(DATA / "d1.xml", beams)
    return assembly, solve_geometry(assembly)


@pytest.fixture(scope="module")
def d2(beams):
    assembly = load_assembly(DATA / "d2.xml", beams)
    return assembly, solve_geometry(assembly)


def _placed(placement) -> tuple[float, float, float, int]:
    return (*placement.origin_mm, math.degrees(placement.theta), placement.z_sign)


def test_d1_placements_by_hand(d1):
    _, geometry = d1
    expected = {"b7": (0.0, 0.0, 0.0, 1), "b4": (0.0, 0.0, 90.0, 1),
                "b5": (B7_J5, 0.0, 90.0, 1), "b8": (0.0, B4_SPAN, 0.0, -1)}
    assert set(geometry.placements) == set(expected)
    for beam, (x, y, degrees, sign) in expected.items():
        assert _placed(geometry.placements[beam]) == pytest.approx((x, y, degrees, sign), abs=1e-6), beam
    assert geometry.prerotations == {} and geometry.warnings == ()
    assert set(geometry.connection_angles_deg.values()) == {90.0}


def test_d1_joint_pose_of_b8j5_in_metres(d1):
    _, geometry = d1
    pose = geometry.joint_poses["b8j5"]
    assert pose.translation == pytest.approx((0.4936, 0.2924, 0.0), abs=1e-9)
    # b8 is flipped: its peg axis points down, its x axis still along the base
    assert pose.axis(2) == pytest.approx([0.0, 0.0, -1.0])
    assert pose.axis(0) == pytest.approx([1.0, 0.0, 0.0])
    assert geometry.beam_poses["b8"].translation == pytest.approx((0.0, 0.2924, 0.0), abs=1e-9)


def test_d1_link_pose_is_at_the_link_centre(d1):
    _, geometry = d1
    # b4l1 runs from 8.6 to 128.6 mm along b4, which stands on b7j1 pointing +y
    assert geometry.link_poses["b4l1"].translation == pytest.approx((0.0, 0.0686, 0.0), abs=1e-9)


CLOSING = [(RAMP / f"{name}.xml", RAMP / "thesis" / "beamset.xml") for name in PLANNABLE_RAMP] + \
          [(DATA / f"d{i}.xml", DATA / "ramp_beams.xml") for i in range(1, 5)]


@pytest.mark.parametrize(("assembly_path", "beamset_path"), CLOSING, ids=lambda p: p.stem)
def test_every_connection_has_its_two_holes_together(ramp, assembly_path, beamset_path):
    assembly = load_assembly(assembly_path, load_beamset(beamset_path))
    geometry = solve_geometry(assembly)
    assert set(geometry.placements) == set(assembly.components)
    for c in assembly.connections:
        poses = geometry.joint_poses
        gap = np.linalg.norm(poses[c.male_joint].position - poses[c.female_joint].position)
        assert gap < 1e-3, f"{assembly.name} {c.name}: holes {gap * 1000:.2f} mm apart"
    assert set(geometry.connection_angles_deg) == {c.name for c in assembly.connections}
    # every beam lies in the base's plane
    assert all(p.translation[2] == 0.0 for p in geometry.joint_poses.values())


def test_d2_diagonal_angle_and_prerotation(d2):
    _, geometry = d2
    angle = math.degrees(math.atan(B4_SPAN / (B8_J4 - B7_J2)))
    assert angle == pytest.approx(50.48, abs=0.01)
    assert geometry.connection_angles_deg["C5"] == pytest.approx(angle, abs=1e-3)
    assert geometry.connection_angles_deg["C6"] == pytest.approx(angle, abs=1e-3)
    assert _placed(geometry.placements["b6"]) == pytest.approx((B7_J2, 0.0, angle, 1), abs=1e-3)
    assert set(geometry.prerotations) == {"b6"}
    # before rotating, b6 stands square on b7j2
    assert _placed(geometry.prerotations["b6"]) == pytest.approx((B7_J2, 0.0, 90.0, 1), abs=1e-6)


def test_d1_with_b8_not_flipped_does_not_close(tmp_path, beams):
    text = (DATA / "d1.xml").read_text()
    assert 'beam="b8" flipped="True"' in text
    path = tmp_path / "d1_unflipped.xml"
    path.write_text(text.replace('beam="b8" flipped="True"', 'beam="b8"'))
    assembly = load_assembly(path, beams)
    assert assembly.flipped == frozenset()
    with pytest.raises(GeometryError) as caught:
        solve_geometry(assembly)
    assert caught.value.path == str(path)
    assert any("C3" in p and "b8j1" in p and "closed side" in p for p in caught.value.problems)
    assert any("C4" in p and "b8j5" in p for p in caught.value.problems)


def test_diagonal_too_short_does_not_close(tmp_path):
    text = (DATA / "ramp_beams.xml").read_text()
    original = '<link name="b6l2" length="163.32">'
    assert original in text
    path = tmp_path / "short_b6.xml"
    path.write_text(text.replace(original, '<link name="b6l2" length="150">'))
    assembly = load_assembly(DATA / "d2.xml", load_beamset(path))
    with pytest.raises(GeometryError) as caught:
        solve_geometry(assembly)
    assert caught.value.path == str(DATA / "d2.xml")
    assert len(caught.value.problems) == 1
    problem = caught.value.problems[0]
    assert "geometry does not close" in problem and "b6" in problem
    # b6's ends are 13.32 mm closer than the 379.0 mm between b7j2 and b8j4
    assert "365.7 mm" in problem and "379.0 mm" in problem
