"""The plain-Python transition systems used to replay plans."""

from __future__ import annotations

import pytest

from joinery.domains.beams.model.assembly import ROBOT
from joinery.domains.beams.model.geometry import solve_geometry
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset
from joinery.domains.beams.planning.facts import coarse_initial_state, fine_initial_state
from joinery.domains.beams.planning.fluents import misaligned_beams
from joinery.domains.beams.planning.locations import build_location_graph
from joinery.domains.beams.planning.transitions import CoarseSystem, FineSystem, Sequencing
from joinery.planners.result import Action
from tests.conftest import DATA


@pytest.fixture(scope="module")
def beams():
    return load_beamset(DATA / "ramp_beams.xml")


@pytest.fixture(scope="module")
def d1(beams):
    return load_assembly(DATA / "d1.xml", beams)


def _placeable(sequencing: Sequencing, beam: str, *assembled: str) -> bool:
    return sequencing.why_not_placeable(beam, set(assembled)) is None


def test_d1_sequencing(d1):
    s = Sequencing(d1)
    assert _placeable(s, "b4", "b7") and _placeable(s, "b5", "b7")
    # b8 caps b4 and b5: both must be in first
    assert not _placeable(s, "b8", "b7")
    assert "caps b5" in s.why_not_placeable("b8", {"b7", "b4"})
    assert "caps b4" in s.why_not_placeable("b8", {"b7", "b5"})
    assert _placeable(s, "b8", "b7", "b4", "b5")
    # once both beams capping b4 are in, b4 cannot go in between
    assert "both beams capping b4" in s.why_not_placeable("b4", {"b7", "b8"})
    assert "already in the assembly" in s.why_not_placeable("b4", {"b7", "b4"})


def test_medium_1_b9_before_b1(ramp, beams):
    s = Sequencing(load_assembly(ramp / "assembly_medium_1.xml", beams))
    assert s.through == frozenset({("b1", "b9")})
    assert _placeable(s, "b9", "b7", "b4")
    assert _placeable(s, "b1", "b7", "b4", "b9")
    # b1 passes through b9: with b1 in, b9 can no longer be put on
    assert "b1, which passes through b9" in s.why_not_placeable("b9", {"b7", "b4", "b1"})
    assert not _placeable(s, "b9", "b7")  # b9 rests on b4


def test_hard_2_b9_threaded_onto_b6_before_b8(ramp, beams):
    s = Sequencing(load_assembly(ramp / "assembly_hard_2.xml", beams))
    assert s.threaded_only("b9")
    assert "not supported" in s.why_not_placeable("b9", {"b7", "b4", "b5"})
    assert _placeable(s, "b9", "b7", "b4", "b5", "b6")
    assert "b6, which passes through b9" in s.why_not_placeable("b9", {"b7", "b4", "b5", "b6", "b8"})
    assert _placeable(s, "b8", "b7", "b4", "b5", "b6", "b9")


def _act(name: str, *args: str) -> Action:
    return Action(0, name, (ROBOT, *args))


def _replay(system: CoarseSystem, state, actions):
    for action in actions:
        why = system.check(state, action)
        assert why is None, f"{action}: {why}"
        state = system.apply(state, action)
    return state


FETCH = [("move", "input_area"), ("pick_up", "{}"), ("move", "intermediate_area"), ("move", "assembly_area")]


def _fetch(thing: str) -> list[Action]:
    return [_act(name, arg.format(thing)) for name, arg in FETCH]


def test_coarse_accepts_a_valid_prefix(d1):
    system = CoarseSystem(d1)
    state = _replay(system, coarse_initial_state(d1), _fetch("b4") + [_act("assemble", "b4")])
    assert ("in_assembly", "b4") in state
    assert ("loc", "b4", "assembly_area") in state and ("loc", ROBOT, "assembly_area") in state
    assert not misaligned_beams(state)


def test_coarse_rejects_what_the_domain_forbids(d1):
    system = CoarseSystem(d1)
    state = _replay(system, coarse_initial_state(d1), _fetch("b4") + [_act("assemble", "b4"), _act("putdown", "b4")]
                    + [_act("move", "intermediate_area")] + _fetch("b5") + [_act("assemble", "b5")])
    # inserting b5 knocked b4 loose
    assert ("misaligned", "b4") in state and ("misaligned", "b5") not in state
    state = _replay(system, state, [_act("putdown", "b5"), _act("move", "intermediate_area")] + _fetch("b8"))
    assert "misaligned beams first: b4" in system.check(state, _act("assemble", "b8"))
    assert "cannot rest in the assembly area" in system.check(state, _act("putdown", "b8"))
    assert system.check(state, _act("move", "input_area")) is not None  # not adjacent
    # with b8 back on the table and b4 pushed, the peg of C1 goes in; C2's peg does not pin b4 to b7
    state = _replay(system, state, [_act("move", "intermediate_area"), _act("putdown", "b8"),
                                    _act("move", "assembly_area"), _act("push", "b4"),
                                    _act("move", "intermediate_area")] + _fetch("peg_c1"))
    assert "peg_c2 does not pin b4 to b7" in system.check(state, _act("fasten", "b4", "b7", "peg_c2"))
    assert "does not pin" in system.check(state, _act("fasten", "b7", "b4", "peg_c1"))
    state = _replay(system, state, [_act("fasten", "b4", "b7", "peg_c1")])
    assert ("fastened", "b4", "b7", "peg_c1") in state and ("in_assembly", "peg_c1") in state


def test_fine_projection_gives_the_coarse_state(d1):
    geometry = solve_geometry(d1)
    graph = build_location_graph(d1, geometry)
    system = FineSystem(d1, graph, frozenset(geometry.prerotations))
    assert system.project(fine_initial_state(d1, graph)) == coarse_initial_state(d1)
    grip = graph.grasp_links["b4"]
    fine = frozenset({("loc_f", ROBOT, "app_b4"), ("in_hand_f", ROBOT, grip), ("loc_f", "b4", "near_tgt_b4"),
                      ("in_hand_f", ROBOT, "peg_c1"), ("fastened_f", "b5j1", "b7j5", "peg_c2"),
                      ("misaligned", "b5")})
    assert system.project(fine) == frozenset({
        ("loc", ROBOT, "assembly_area"), ("in_hand", ROBOT, "b4"), ("loc", "b4", "assembly_area"),
        ("in_hand", ROBOT, "peg_c1"), ("fastened", "b5", "b7", "peg_c2"), ("misaligned", "b5")})
