"""Zooming (REBA) for the beam task, and the location-pruning heuristic (thesis 4.2.1).

The fine problem of a coarse transition keeps only the relevant things (in the
action, in fluents that change, in its executability conditions) and the fine
locations of the places the robot is in before and after. Pruning further drops
the locations that belong to things outside that set.
"""

from __future__ import annotations

from joinery.domains.beams.model.assembly import Assembly
from joinery.domains.robot.fluents import held_thing, place_of
from joinery.planners.result import Action, Fluent, State

from ..model.assembly import ROBOT
from .fluents import things_in_assembly
from .locations import LocationGraph


def relevant_things(assembly: Assembly, before: State, action: Action, after: State) -> set[str]:
    """Things named by the action, in changed fluents, or checked by its conditions."""
    things = set(assembly.movable) | set(assembly.pegs) | {assembly.base}
    relevant = {a for a in action.args if a in things}
    for fluent in before ^ after:
        relevant |= {a for a in fluent[1:] if a in things}
    held = held_thing(before, ROBOT)
    if held is not None:
        relevant.add(held)
    if action.name == "assemble":
        # supported / capped / through conditions read every beam already in
        relevant |= things_in_assembly(before) & set(assembly.components)
    return relevant


def relevant_places(before: State, after: State) -> set[str]:
    """The places the robot is at before and after."""
    return {place for state in (before, after) if (place := place_of(state, ROBOT)) is not None}


def zoom_locations(graph: LocationGraph, places: set[str], things: set[str], robot_at: str, prune: bool) -> set[str]:
    """Fine locations inside the relevant places; pruned to those of relevant things."""
    keep = set(things)
    if prune:
        owner = graph.by_name[robot_at].owner
        if owner is not None:
            keep.add(owner)  # the robot must be able to leave where it stands
    return {loc.name for loc in graph.locations
            if loc.area in places and (not prune or loc.owner is None or loc.owner in keep)}


def restrict(state: State, names: set[str]) -> frozenset[Fluent]:
    """The fluents of a state that speak only of the zoomed names (objects, parts, places)."""
    return frozenset(f for f in state if all(a in names for a in f[1:]))
