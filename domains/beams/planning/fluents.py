"""The beam task's own fluents (``beams/*.lp``): constructors and queries.

The robot's fluents (``loc``, ``in_hand``, ``loc_f``, ``in_hand_f``) are in
``joinery.domains.robot.fluents``; these are the ones the beam programs add, as the
plain tuples the planners trade (``Fluent``: the predicate name, then its arguments):

- ``in_assembly(T)``: beam or peg T is in the assembly (every layer);
- ``misaligned(B)``: beam B is in the assembly but knocked out of place (coarse, fine);
- ``fastened(M,F,P)``: peg P pins male beam M to female beam F (coarse, and the goals);
- ``fastened_f(JM,JF,P)``: the same between the male joint JM and the female joint JF (fine).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from joinery.domains.beams.model.assembly import Connection
from joinery.planners.result import Fluent

IN_ASSEMBLY = "in_assembly"
MISALIGNED = "misaligned"
FASTENED = "fastened"
FASTENED_F = "fastened_f"


# -- constructors --------------------------------------------------------------
def in_assembly(thing: str) -> Fluent:
    """``in_assembly(T)``: the beam or peg ``thing`` is in the assembly."""
    return (IN_ASSEMBLY, thing)


def misaligned(beam: str) -> Fluent:
    """``misaligned(B)``: ``beam`` is in the assembly but out of place (a push aligns it)."""
    return (MISALIGNED, beam)


def fastened(male_beam: str, female_beam: str, peg: str) -> Fluent:
    """``fastened(M,F,P)``: ``peg`` pins ``male_beam`` to ``female_beam``."""
    return (FASTENED, male_beam, female_beam, peg)


def fastened_f(male_joint: str, female_joint: str, peg: str) -> Fluent:
    """``fastened_f(JM,JF,P)``: ``peg`` pins ``male_joint`` to ``female_joint``."""
    return (FASTENED_F, male_joint, female_joint, peg)


def fastened_of(connection: Connection) -> Fluent:
    """``fastened`` of the connection's beams and peg (what a goal asks for)."""
    return fastened(connection.male_beam, connection.female_beam, connection.peg)


def fastened_f_of(connection: Connection) -> Fluent:
    """``fastened_f`` of the connection's joints and peg."""
    return fastened_f(connection.male_joint, connection.female_joint, connection.peg)


# -- tests ---------------------------------------------------------------------
def is_in_assembly(fluent: Fluent) -> bool:
    return len(fluent) == 2 and fluent[0] == IN_ASSEMBLY


def is_misaligned(fluent: Fluent) -> bool:
    return len(fluent) == 2 and fluent[0] == MISALIGNED


def is_fastened(fluent: Fluent) -> bool:
    return len(fluent) == 4 and fluent[0] == FASTENED


def is_fastened_f(fluent: Fluent) -> bool:
    return len(fluent) == 4 and fluent[0] == FASTENED_F


# -- queries (a state, or a goal: any collection of fluents) -------------------
def things_in_assembly(state: Iterable[Fluent]) -> set[str]:
    """Every beam (the base included) and peg ``in_assembly`` names."""
    return {f[1] for f in state if is_in_assembly(f)}


def misaligned_beams(state: Iterable[Fluent]) -> set[str]:
    """Every beam ``misaligned`` names."""
    return {f[1] for f in state if is_misaligned(f)}


def fastened_pegs(state: Iterable[Fluent]) -> set[str]:
    """The pegs of every ``fastened`` (coarse)."""
    return {f[3] for f in state if is_fastened(f)}


def fastened_beams(state: Iterable[Fluent]) -> set[str]:
    """The beams, male and female, of every ``fastened`` (coarse)."""
    return {b for f in state if is_fastened(f) for b in f[1:3]}


def fastened_pegs_f(state: Iterable[Fluent]) -> set[str]:
    """The pegs of every ``fastened_f`` (fine)."""
    return {f[3] for f in state if is_fastened_f(f)}


# -- resolutions ---------------------------------------------------------------
def coarse_beam_fluent(fluent: Fluent, beam_of_joint: Callable[[str], str]) -> Fluent | None:
    """The coarse fluent a fine beam fluent projects onto (the bridge axioms of ``beams/fine_bridge.lp``).

    ``in_assembly`` and ``misaligned`` are their own projection; ``fastened_f(JM,JF,P)``
    gives ``fastened(beam_of_joint(JM), beam_of_joint(JF), P)``; any other fluent gives None.
    """
    if is_in_assembly(fluent) or is_misaligned(fluent):
        return fluent
    if is_fastened_f(fluent):
        return fastened(beam_of_joint(fluent[1]), beam_of_joint(fluent[2]), fluent[3])
    return None
