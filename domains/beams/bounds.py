"""Admissible lower bounds on plan length from the remaining work (never above optimum).

Proving short horizons impossible dominates solving time, so every horizon search
starts at these bounds instead of at 0.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable

from joinery.planners.result import Action, Fluent, State

from .facts import ROBOT
from .locations import ASSEMBLY_AREA, LocationGraph, LocationKind, area_distance
from .model import Assembly

def coarse_lower_bound(assembly: Assembly, state: State, goal: Iterable[Fluent]) -> int:
    """Moves, picks, insertions, releases and pushes any plan for ``goal`` needs."""
    goal = [g for g in goal if g not in state]
    here = next(f[2] for f in state if f[0] == "loc" and f[1] == ROBOT)
    held = next((f[2] for f in state if f[0] == "in_hand" and f[1] == ROBOT), None)
    assembled = {f[1] for f in state if f[0] == "in_assembly"}
    misaligned = {f[1] for f in state if f[0] == "misaligned"}
    beams = [g[1] for g in goal if g[0] == "in_assembly"]
    pegs = [g[3] for g in goal if g[0] == "fastened"]
    items = beams + pegs
    if not items:
        return 0
    carried = held if held in items else None
    places = [next(f[2] for f in state if f[0] == "loc" and f[1] == item) for item in items if item != carried]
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
        pairs = {b for g in goal if g[0] == "fastened" for b in g[1:3]}
        cost += len(pairs & misaligned)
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
    here = next(f[2] for f in state if f[0] == "loc_f" and f[1] == ROBOT)
    hops = distances(edges, here)
    args = action.args
    if action.name == "move":
        sites = {l for l in locations if graph.by_name[l].area == args[1]}
        extra = 0
    elif action.name in ("pick_up", "push"):
        sites = {f[2] for f in state if f[0] == "loc_f" and f[1] == args[1]}
        extra = 1
    elif action.name == "assemble":
        sites = {graph.of(args[1], LocationKind.APPROACH)}  # type: ignore[arg-type]
        extra = 1
    elif action.name == "fasten":
        sites = {graph.of(args[3], LocationKind.APPROACH)}  # type: ignore[arg-type]
        extra = 1
    else:
        sites = {here}
        extra = 1
    reachable = [hops[s] for s in sites if s in hops]
    return (min(reachable) if reachable else 0) + extra
