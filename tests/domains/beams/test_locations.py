"""The location graph: which locations exist, how they connect and where they are."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.domains.beams.model.geometry import solve_geometry
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset
from joinery.domains.beams.planning.locations import (
    AREAS,
    ASSEMBLY_AREA,
    INPUT_AREA,
    Layout,
    LocationKind,
    build_location_graph,
)
from tests.conftest import DATA


def _task(path, layout=None):
    assembly = load_assembly(path, load_beamset(DATA / "ramp_beams.xml"))
    geometry = solve_geometry(assembly)
    return assembly, geometry, build_location_graph(assembly, geometry, layout)


@pytest.fixture(scope="module")
def d1():
    return _task(DATA / "d1.xml")


@pytest.fixture(scope="module")
def d2():
    return _task(DATA / "d2.xml")


@pytest.fixture(scope="module")
def medium_1(ramp):
    return _task(ramp / "assembly_medium_1.xml")


@pytest.fixture(params=["d1", "d2"])
def task(request):
    return request.getfixturevalue(request.param)


def test_every_movable_beam_and_peg_has_input_approach_and_target(task):
    assembly, _, graph = task
    for thing in (*assembly.movable, *assembly.pegs):
        for kind, area in ((LocationKind.INPUT, INPUT_AREA), (LocationKind.APPROACH, ASSEMBLY_AREA),
                           (LocationKind.TARGET, ASSEMBLY_AREA)):
            name = graph.of(thing, kind)
            assert name is not None, f"{thing} has no {kind.value} location"
            assert graph.by_name[name].area == area
    # the base is already in place: it has only its target
    owned = {loc.kind for loc in graph.locations if loc.owner == assembly.base and loc.kind is not LocationKind.NEAR}
    assert owned == {LocationKind.TARGET}
    assert len(graph.by_name) == len(graph.locations)


def test_only_the_angled_beam_has_a_prerotate_location(d1, d2):
    assert [loc.name for loc in d1[2].locations if loc.kind is LocationKind.PREROTATE] == []
    prerotate = [loc for loc in d2[2].locations if loc.kind is LocationKind.PREROTATE]
    assert [(loc.name, loc.owner) for loc in prerotate] == [("prerot_b6", "b6")]
    assert set(d2[2].neighbours("prerot_b6")) >= {"app_b6", "tgt_b6"}


def test_beam_passing_through_has_a_through_location(medium_1):
    _, _, graph = medium_1
    assert graph.of("b1", LocationKind.THROUGH) == "thru_b1"
    assert graph.by_name["thru_b1"].area == ASSEMBLY_AREA
    assert set(graph.neighbours("thru_b1")) >= {"app_b1", "tgt_b1"}


def test_d1_has_no_through_location(d1):
    assert not any(loc.kind is LocationKind.THROUGH for loc in d1[2].locations)


def test_every_location_but_above_has_a_near_location(task):
    _, _, graph = task
    originals = [loc for loc in graph.locations if loc.kind is not LocationKind.NEAR]
    nears = {loc.name: loc for loc in graph.locations if loc.kind is LocationKind.NEAR}
    expected = {f"near_{loc.name}" for loc in originals if loc.kind is not LocationKind.ABOVE}
    assert set(nears) == expected
    assert graph.near_to == frozenset((f"near_{loc.name}", loc.name) for loc in originals
                                      if loc.kind is not LocationKind.ABOVE)
    plain = {loc.name for loc in originals}
    for loc in originals:
        if loc.kind is LocationKind.ABOVE:
            continue
        near = nears[f"near_{loc.name}"]
        assert (near.nominal, near.area, near.owner) == (loc.name, loc.area, loc.owner)
        around = {n for n in graph.neighbours(loc.name) if n in plain}
        assert around <= set(graph.neighbours(near.name)), near.name
        assert loc.name not in graph.neighbours(near.name)


def test_intermediate_waypoint_joins_the_other_two(task):
    _, _, graph = task
    above = {area: f"above_{area}" for area in AREAS}
    assert all(graph.by_name[name].kind is LocationKind.ABOVE for name in above.values())
    assert {above["input_area"], above["assembly_area"]} <= set(graph.neighbours(above["intermediate_area"]))
    assert above["assembly_area"] not in graph.neighbours(above["input_area"])


def test_next_to_is_symmetric_and_between_known_locations(task):
    _, _, graph = task
    for a, b in graph.next_to:
        assert a in graph.by_name and b in graph.by_name and a != b
        assert b in graph.neighbours(a) and a in graph.neighbours(b)


def test_placement_kinds(d2, medium_1):
    for _, _, graph in (d2, medium_1):
        for loc in graph.locations:
            expected = loc.kind in (LocationKind.APPROACH, LocationKind.THROUGH, LocationKind.PREROTATE,
                                    LocationKind.NEAR, LocationKind.ABOVE)
            assert loc.non_placement is expected, loc.name
        kinds = {loc.kind for loc in graph.locations}
        assert {LocationKind.TARGET, LocationKind.INPUT, LocationKind.TABLE} <= kinds


def test_peg_target_sits_above_its_hole(d1):
    _, _, graph = d1
    origin = np.array(Layout().assembly_origin)
    hole_b7j5 = np.array([0.4936, 0.0, 0.0])  # the female joint of C2, in the assembly frame
    target = graph.by_name["tgt_peg_c2"]
    assert target.pose.position == pytest.approx(origin + hole_b7j5 + [0.0, 0.0, 0.03], abs=1e-9)
    assert target.pose.axis(2) == pytest.approx([0.0, 0.0, -1.0])  # gripper points down
    assert graph.object_poses[("peg_c2", "tgt_peg_c2")].position == pytest.approx(origin + hole_b7j5, abs=1e-9)


def test_beam_target_object_pose_is_its_geometry_moved_to_the_assembly_origin(d1):
    _, _, graph = d1
    origin = np.array(Layout().assembly_origin)
    # b5 stands on b7j5 pointing +y
    pose = graph.object_poses[("b5", "tgt_b5")]
    assert pose.position == pytest.approx(origin + [0.4936, 0.0, 0.0], abs=1e-9)
    assert pose.axis(0) == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)


def test_targets_move_with_the_assembly_origin(d2):
    _, _, graph = d2
    shift = np.array([0.7, 0.2, 0.1])
    moved_layout = Layout(assembly_origin=tuple(np.array(Layout().assembly_origin) + shift))
    _, _, moved = _task(DATA / "d2.xml", moved_layout)
    for loc in graph.locations:
        if loc.kind is LocationKind.TARGET:
            assert moved.by_name[loc.name].pose.position == pytest.approx(loc.pose.position + shift, abs=1e-9)
        elif loc.area == INPUT_AREA:
            assert moved.by_name[loc.name].pose.position == pytest.approx(loc.pose.position, abs=1e-9)
