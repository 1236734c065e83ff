"""Admissible lower bounds on plan length from the remaining work (never above optimum).

Proving short horizons impossible dominates solving time, so every horizon search
starts at these bounds instead of at 0.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

from joinery.domains.beams.model.assembly import Assembly
from joinery.domains.robot.fluents import held_thing, location_of, place_of
from joinery.planners.result import Action, Fluent, State

from ..model.assembly import ROBOT
from .fluents import fastened_beams, fastened_pegs, misaligned_beams, things_in_assembly
from .locations import ASSEMBLY_AREA, LocationGraph, LocationKind, area_distance


def _where(thing: str, place: str | None) -> str:
    """``place``, where the state puts ``thing``: the bounds need every item they count placed."""
    if place is None:
        raise ValueError(f"{thing} is nowhere in the state the bound is asked for")
    return place


def coarse_lower_bound(assembly: Assembly, state: State, goal: Iterable[Fluent]) -> int:
    """Moves, picks, insertions, releases and pushes any plan for ``goal`` needs."""
    goal = [g for g in goal if g not in state]
    here = _where(ROBOT, place_of(state, ROBOT))
    held = held_thing(state, ROBOT)
    assembled = things_in_assembly(state)
    misaligned = misaligned_beams(state)
    beams = sorted(things_in_assembly(goal))
    pegs = sorted(fastened_pegs(goal))
    items = beams + pegs
    if not items:
        return 0
    carried = held if held in items else None
    places = [_where(item, place_of(state, item)) for item in items if item != carried]
    round_trip = 2 * min((area_distance(p, ASSEMBLY_AREA) for p in places), default=0)
    cost = len(items) + len(places)  # one insertion each, one pick-up per item not in hand
    if carried:
        cost += area_distance(here, ASSEMBLY_AREA) + round_trip * len(places)
    else:
        if held is not None:
            cost += 1  # put down what is in hand first
        cost += min(area_distance(here, p) + area_distance(p, ASSEMBLY_AREA) for p in places)
        cost += round_trip * (len(places) - 1)
    cost += len(beams) if pegs else max(0, len(beams) - 1)  # release each inserted beam before more work
    if held is not None and held in assembled:
        cost += 1
    non_base = {b for b in assembled if b in assembly.movable}
    if beams:
        m = len(beams)
        cost += len(misaligned & non_base) + (m - 1) * len(non_base) + (m - 1) * (m - 2) // 2
        if m == 1:
            mates = {c.beam_of_other_side(beams[0]) for c in assembly.connections_of(beams[0]) if c.peg in pegs}
            cost += len(mates & non_base)
    else:
        cost += len(fastened_beams(goal) & misaligned)
    return cost


def coarse_upper_bound(assembly: Assembly, state: State, goal: Iterable[Fluent]) -> int:
    """A bound no shortest plan exceeds when one exists: slack for extra pushes and moves."""
    return coarse_lower_bound(assembly, state, goal) + 2 * len(assembly.components) + 8


def distances(graph_edges: dict[str, set[str]], start: str) -> dict[str, int]:
    """Breadth-first hop counts over the zoomed location graph."""
    seen = {start: 0}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for nxt in graph_edges.get(node, ()):
            if nxt not in seen:
                seen[nxt] = seen[node] + 1
                queue.append(nxt)
    return seen


def fine_lower_bound(graph: LocationGraph, locations: set[str], state: State, action: Action) -> int:
    """Hops to where the coarse action happens, plus the action itself."""
    edges: dict[str, set[str]] = {name: set() for name in locations}
    for a, b in graph.next_to:
        if a in locations and b in locations:
            edges[a].add(b)
            edges[b].add(a)
    for near, nominal in graph.near_to:
        if near in locations and nominal in locations:
            edges[near].add(nominal)
    here = _where(ROBOT, location_of(state, ROBOT))
    hops = distances(edges, here)
    args = action.args
    if action.name == "move":
        sites = {name for name in locations if graph.by_name[name].area == args[1]}
        extra = 0
    elif action.name in ("pick_up", "push"):
        sites = {s for s in [location_of(state, args[1])] if s is not None}
        extra = 1
    elif action.name == "assemble":
        sites = {graph.owned(args[1], LocationKind.APPROACH)}
        extra = 1
    elif action.name == "fasten":
        sites = {graph.owned(args[3], LocationKind.APPROACH)}
        extra = 1
    else:
        sites = {here}
        extra = 1
    reachable = [hops[s] for s in sites if s in hops]
    return (min(reachable) if reachable else 0) + extra
