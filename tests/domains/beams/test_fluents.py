"""The beam task's fluent constructors, tests, queries and projection."""

from __future__ import annotations

from joinery.domains.beams.model.assembly import Connection, FitKind
from joinery.domains.beams.planning.fluents import (
    coarse_beam_fluent,
    fastened,
    fastened_beams,
    fastened_f,
    fastened_f_of,
    fastened_of,
    fastened_pegs,
    fastened_pegs_f,
    in_assembly,
    is_fastened,
    is_fastened_f,
    is_in_assembly,
    is_misaligned,
    misaligned,
    misaligned_beams,
    things_in_assembly,
)
from joinery.domains.robot.fluents import loc

C1 = Connection("c1", "b4", "b4j1", "b7", "b7j2", FitKind.INTO, "peg_c1")


def test_constructors_spell_the_asp_atoms():
    assert in_assembly("b4") == ("in_assembly", "b4")
    assert misaligned("b4") == ("misaligned", "b4")
    assert fastened("b4", "b7", "peg_c1") == ("fastened", "b4", "b7", "peg_c1") == fastened_of(C1)
    assert fastened_f("b4j1", "b7j2", "peg_c1") == ("fastened_f", "b4j1", "b7j2", "peg_c1") == fastened_f_of(C1)


def test_tests_recognise_only_their_predicate():
    assert is_in_assembly(in_assembly("b4")) and not is_in_assembly(misaligned("b4"))
    assert is_misaligned(misaligned("b4")) and not is_misaligned(loc("b4", "p"))
    assert is_fastened(fastened_of(C1)) and not is_fastened(fastened_f_of(C1))
    assert is_fastened_f(fastened_f_of(C1)) and not is_fastened_f(fastened_of(C1))


def test_queries():
    state = {in_assembly("b7"), in_assembly("b4"), in_assembly("peg_c1"), misaligned("b4"),
             fastened_of(C1), fastened_f("b5j1", "b7j5", "peg_c2"), loc("b5", "input_area")}
    assert things_in_assembly(state) == {"b7", "b4", "peg_c1"}
    assert misaligned_beams(state) == {"b4"}
    assert fastened_pegs(state) == {"peg_c1"} and fastened_beams(state) == {"b4", "b7"}
    assert fastened_pegs_f(state) == {"peg_c2"}


def test_coarse_projection_of_beam_fluents():
    beam_of_joint = {"b4j1": "b4", "b7j2": "b7"}.__getitem__
    assert coarse_beam_fluent(fastened_f_of(C1), beam_of_joint) == fastened_of(C1)
    assert coarse_beam_fluent(in_assembly("b4"), beam_of_joint) == in_assembly("b4")
    assert coarse_beam_fluent(misaligned("b4"), beam_of_joint) == misaligned("b4")
    assert coarse_beam_fluent(loc("b4", "p"), beam_of_joint) is None
