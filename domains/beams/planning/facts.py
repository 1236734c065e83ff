"""The beam task as ASP facts for each layer, and its initial states.

Pure functions of the model, geometry and location graph: every fact is a tuple
(predicate, argument, ...) that the solver turns into an atom.
"""

from __future__ import annotations

from collections.abc import Iterable

from joinery.domains.beams.model.assembly import ROBOT, Assembly, FitKind
from joinery.domains.robot.fluents import loc, loc_f
from joinery.planners.result import Fluent, Term

from .fluents import fastened_of, in_assembly, things_in_assembly
from .locations import (
    AREA_LINKS,
    AREAS,
    ASSEMBLY_AREA,
    INPUT_AREA,
    INTERMEDIATE_AREA,
    LocationGraph,
    LocationKind,
    area_distance,
)


def sequencing_facts(assembly: Assembly) -> list[Fluent]:
    """beam/1, base/1, fits_into/2, fits_through/2: the abstract domain's instance."""
    facts: list[Fluent] = [("beam", b) for b in assembly.components]
    facts.append(("base", assembly.base))
    for c in assembly.connections:
        facts.append((c.kind.value, c.male_beam, c.female_beam))
    return facts


def coarse_facts(assembly: Assembly) -> list[Term]:
    """The coarse instance: sequencing facts, robot/1, place/1, next_to/2, distance/3 (moves
    between two areas, an integer), peg/1 and peg_for/3."""
    facts: list[Term] = [*sequencing_facts(assembly)]
    facts.append(("robot", ROBOT))
    facts += [("place", p) for p in AREAS]
    facts += [("next_to", a, b) for a, b in AREA_LINKS]
    facts += [("distance", a, b, area_distance(a, b)) for a in AREAS for b in AREAS]
    for c in assembly.connections:
        facts += [("peg", c.peg), ("peg_for", c.peg, c.male_beam, c.female_beam)]
    return facts


def coarse_initial_state(assembly: Assembly) -> frozenset[Fluent]:
    state: set[Fluent] = {loc(ROBOT, INTERMEDIATE_AREA), in_assembly(assembly.base), loc(assembly.base, ASSEMBLY_AREA)}
    for thing in (*assembly.movable, *assembly.pegs):
        state.add(loc(thing, INPUT_AREA))
    return frozenset(state)


def fine_initial_state(assembly: Assembly, graph: LocationGraph) -> frozenset[Fluent]:
    state: set[Fluent] = {loc_f(ROBOT, f"above_{INTERMEDIATE_AREA}"), in_assembly(assembly.base),
                          loc_f(assembly.base, graph.owned(assembly.base, LocationKind.TARGET))}
    for thing in (*assembly.movable, *assembly.pegs):
        state.add(loc_f(thing, graph.owned(thing, LocationKind.INPUT)))
    return frozenset(state)


def subgoals(assembly: Assembly, sequence: Iterable[str], state: frozenset[Fluent]) -> list[tuple[Fluent, ...]]:
    """One coarse goal per abstract step: the beam in, and pegged to every beam before it.

    Connections between beams already in but not yet pegged (after a failure) come first.
    """
    placed = things_in_assembly(state) & set(assembly.components)
    goals: list[tuple[Fluent, ...]] = []
    repairs = tuple(fastened_of(c) for c in assembly.connections
                    if set(c.beams) <= placed and fastened_of(c) not in state)
    if repairs:
        goals.append(repairs)
    for beam in sequence:
        goal: list[Fluent] = [in_assembly(beam)]
        for c in assembly.connections_of(beam):
            if c.beam_of_other_side(beam) in placed:
                goal.append(fastened_of(c))
        placed.add(beam)
        goals.append(tuple(goal))
    return goals


def full_goal(assembly: Assembly) -> tuple[Fluent, ...]:
    goal: list[Fluent] = [in_assembly(b) for b in assembly.movable]
    goal += [fastened_of(c) for c in assembly.connections]
    return tuple(goal)


def fine_static_facts(assembly: Assembly, things: Iterable[str], needs_rotation: Iterable[str],
                      task: bool) -> list[Fluent]:
    """Joints and mates of the zoomed beams; with ``task`` also what sequencing reads."""
    things = set(things)
    beams = [b for b in assembly.beams if b.name in things]
    facts: list[Fluent] = [("robot", ROBOT)]
    facts += [("joint_of", j.name, b.name) for b in beams for j in b.joints]
    if not task:
        return facts
    facts += sequencing_facts(assembly)
    kinds = {FitKind.INTO: "into", FitKind.THROUGH: "through"}
    for c in assembly.connections:
        if c.male_beam in things:
            facts.append(("mate", c.male_beam, c.male_joint, c.female_beam, c.female_joint, kinds[c.kind]))
        if c.female_beam in things:
            facts.append(("mate", c.female_beam, c.female_joint, c.male_beam, c.male_joint, kinds[c.kind]))
    facts += [("needs_rotation", b) for b in needs_rotation if b in things]
    return facts


def fine_object_facts(assembly: Assembly, graph: LocationGraph, things: Iterable[str],
                      locations: set[str]) -> list[Fluent]:
    """Facts about the zoomed things and locations."""
    facts: list[Fluent] = []
    roles = {LocationKind.APPROACH: "approach_of", LocationKind.TARGET: "target_of",
             LocationKind.THROUGH: "through_of", LocationKind.PREROTATE: "prerotate_of"}
    tables = [spot.name for spot in graph.locations if spot.kind is LocationKind.TABLE and spot.name in locations]
    for thing in things:
        if thing in assembly.pegs:
            c = assembly.connection_of_peg(thing)
            part = thing
            facts += [("peg", thing), ("peg_joints", thing, c.male_joint, c.female_joint)]
        else:
            part = graph.grasp_links[thing]
        facts += [("part_of", part, thing), ("graspable", part)]
        for spot in graph.locations:
            if spot.owner != thing or spot.name not in locations:
                continue
            if spot.kind in roles:
                facts.append((roles[spot.kind], thing, spot.name))
            if spot.kind in (LocationKind.INPUT, LocationKind.TARGET):
                facts.append(("may_rest", part, spot.name))
        facts += [("may_rest", part, t) for t in tables]
    for name in sorted(locations):
        spot = graph.by_name[name]
        facts += [("location", name), ("in_area", name, spot.area)]
        if spot.non_placement:
            facts.append(("non_placement", name))
        if spot.reached_only_by_assembly:
            facts.append(("assembly_only", name))
    facts += [("next_to_f", a, b) for a, b in sorted(graph.next_to) if a in locations and b in locations]
    facts += [("near_to", n, m) for n, m in sorted(graph.near_to) if n in locations and m in locations]
    return facts
