"""The beam task's transition systems in plain Python, independent of the ASP programs.

Used to validate every plan by replay: ``check`` says why an action cannot be
executed in a state (None when it can), ``apply`` returns the successor state and
``FineSystem.project`` maps a fine state onto its coarse state (bridge axioms).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from joinery.domains.beams.model.assembly import Assembly, Connection, FitKind
from joinery.domains.robot.fluents import (
    coarse_robot_fluent,
    held_part,
    held_thing,
    in_hand,
    in_hand_f,
    location_of,
    moved_f,
    place_of,
)
from joinery.domains.robot.transitions import FINE, RobotSystem
from joinery.planners.result import Action, State

from ..model.assembly import ROBOT
from .fluents import (
    coarse_beam_fluent,
    fastened,
    fastened_f,
    in_assembly,
    misaligned,
    misaligned_beams,
    things_in_assembly,
)
from .locations import AREA_LINKS, ASSEMBLY_AREA, LocationGraph, LocationKind


@dataclass(frozen=True)
class Sequencing:
    """Which beam may join the assembly given the beams already in it."""

    assembly: Assembly

    @cached_property
    def into(self) -> frozenset[tuple[str, str]]:
        return frozenset((c.male_beam, c.female_beam) for c in self.assembly.connections if c.kind is FitKind.INTO)

    @cached_property
    def through(self) -> frozenset[tuple[str, str]]:
        return frozenset((c.male_beam, c.female_beam) for c in self.assembly.connections if c.kind is FitKind.THROUGH)

    def cappers(self, beam: str) -> set[str]:
        """Beams an end of ``beam`` goes into (two or more cap it)."""
        return {f for m, f in self.into if m == beam}

    def threaded_only(self, beam: str) -> bool:
        has_fit = any(beam in pair for pair in self.into) or any(m == beam for m, _ in self.through)
        return not has_fit and any(f == beam for _, f in self.through)

    def enclosed(self, beam: str, assembled: set[str]) -> bool:
        return len(self.cappers(beam) & assembled) >= 2

    def why_not_placeable(self, beam: str, assembled: set[str]) -> str | None:
        if beam in assembled:
            return f"{beam} is already in the assembly"
        supported = (any(m == beam and f in assembled or f == beam and m in assembled for m, f in self.into)
                     or any(m == beam and f in assembled for m, f in self.through)
                     or (self.threaded_only(beam) and any(f == beam and m in assembled for m, f in self.through)))
        if not supported:
            return f"{beam} is not supported by any beam in the assembly"
        if self.enclosed(beam, assembled):
            return f"both beams capping {beam} are already in the assembly"
        for m, f in self.through:
            if f == beam and m in assembled and (not self.threaded_only(beam) or self.enclosed(m, assembled)):
                return f"{m}, which passes through {beam}, is already in the assembly"
        for capped in {m for m, _ in self.into}:
            caps = self.cappers(capped)
            if beam in caps and len(caps) >= 2 and capped not in assembled and (caps - {beam}) & assembled:
                return f"{beam} caps {capped}, which is not in the assembly yet"
        return None


def _pinned_by(assembly: Assembly, peg: str) -> Connection | None:
    """The connection ``peg`` fastens (None: it is no peg of the assembly)."""
    return assembly.connection_of_peg(peg) if peg in assembly.pegs else None


def _beam_with(assembly: Assembly, joint: str) -> str | None:
    """The beam that has ``joint`` (None: no beam of the assembly has it)."""
    try:
        return assembly.beam_of_joint(joint)
    except KeyError:
        return None


class AbstractSystem:
    """States are sets of in_assembly(B); the only action is assemble(B)."""

    def __init__(self, assembly: Assembly):
        self.sequencing = Sequencing(assembly)

    def check(self, state: State, action: Action) -> str | None:
        if action.name != "assemble" or len(action.args) != 1:
            return f"unknown abstract action {action}"
        return self.sequencing.why_not_placeable(action.args[0], things_in_assembly(state))

    def apply(self, state: State, action: Action) -> State:
        return state | {in_assembly(action.args[0])}


class CoarseSystem(RobotSystem):
    """The coarse robot-task domain: the robot domain's move, pick_up, putdown; assemble, fasten, push."""

    def __init__(self, assembly: Assembly):
        super().__init__(ROBOT)
        self.assembly = assembly
        self.sequencing = Sequencing(assembly)
        self.adjacent = {(a, b) for a, b in AREA_LINKS} | {(b, a) for a, b in AREA_LINKS}
        self.things = set(assembly.movable) | set(assembly.pegs)

    def check_move(self, state: State, target: str, here: str | None) -> str | None:
        if (here, target) not in self.adjacent:
            return f"{target} is not next to {here}"
        held = held_thing(state, ROBOT)
        return f"holding {held}, which is in the assembly" if held in things_in_assembly(state) else None

    def check_pick_up(self, state: State, target: str, here: str | None) -> str | None:
        if target not in self.things or target in things_in_assembly(state):
            return f"{target} cannot be picked up"
        return super().check_pick_up(state, target, here)

    def check_putdown(self, state: State, target: str, here: str | None) -> str | None:
        if here == ASSEMBLY_AREA and target not in things_in_assembly(state):
            return f"{target} cannot rest in the assembly area before it is assembled"
        return None

    def check_own(self, state: State, action: Action) -> str | None:
        a = action.args
        here = place_of(state, ROBOT)
        held = held_thing(state, ROBOT)
        assembled = things_in_assembly(state)
        unaligned = misaligned_beams(state)
        if action.name == "assemble" and len(a) == 2:
            if held != a[1] or here != ASSEMBLY_AREA:
                return f"{a[1]} is not held in the assembly area"
            if unaligned:
                return f"misaligned beams first: {', '.join(sorted(unaligned))}"
            return self.sequencing.why_not_placeable(a[1], assembled)
        elif action.name == "fasten" and len(a) == 4:
            male, female, peg = a[1], a[2], a[3]
            c = _pinned_by(self.assembly, peg)
            if c is None or (c.male_beam, c.female_beam) != (male, female):
                return f"{peg} does not pin {male} to {female}"
            if held != peg or here != ASSEMBLY_AREA:
                return f"{peg} is not held in the assembly area"
            if not {male, female} <= assembled or {male, female} & unaligned:
                return f"{male} and {female} are not both assembled and aligned"
        elif action.name == "push" and len(a) == 2:
            if a[1] not in unaligned or held is not None or here != ASSEMBLY_AREA:
                return f"cannot push {a[1]} (not misaligned, hand full or robot away)"
        else:
            return f"unknown coarse action {action}"
        return None

    def apply_own(self, state: State, action: Action) -> State:
        a = action.args
        s = set(state)
        if action.name == "assemble":
            for beam in things_in_assembly(state):
                if beam != self.assembly.base and beam not in self.assembly.pegs:
                    s.add(misaligned(beam))
            s.add(in_assembly(a[1]))
        elif action.name == "fasten":
            s |= {fastened(a[1], a[2], a[3]), in_assembly(a[3])}
            s.discard(in_hand(ROBOT, a[3]))
        elif action.name == "push":
            s.discard(misaligned(a[1]))
        return frozenset(s)


class FineSystem(RobotSystem):
    """The fine refinement over the location graph; ``project`` gives the coarse state."""

    layer = FINE

    def __init__(self, assembly: Assembly, graph: LocationGraph, needs_rotation: frozenset[str]):
        super().__init__(ROBOT)
        self.assembly, self.graph, self.needs_rotation = assembly, graph, needs_rotation
        self.coarse = CoarseSystem(assembly)
        self.part_of = {graph.grasp_links[b]: b for b in assembly.movable} | {p: p for p in assembly.pegs}
        self.neighbours = {spot.name: set(graph.neighbours(spot.name)) for spot in graph.locations}

    def thing_of(self, part: str) -> str:
        """The beam of a grasp link, or the peg itself."""
        return self.part_of[part]

    def project(self, state: State) -> State:
        """The coarse state: the bridge axioms map each fine fluent; any other fluent stays."""
        return frozenset(coarse_robot_fluent(f, self._area, self.thing_of)
                         or coarse_beam_fluent(f, self.assembly.beam_of_joint) or f for f in state)

    def _area(self, location: str) -> str:
        return self.graph.by_name[location].area

    def _seats(self, beam: str, assembled: set[str]) -> tuple[list[str], list[str]]:
        seats: list[str] = []
        threads: list[str] = []
        for c in self.assembly.connections_of(beam):
            if c.beam_of_other_side(beam) in assembled:
                (threads if c.kind is FitKind.THROUGH else seats).append(c.joint_of(beam))
        return sorted(seats), sorted(threads)

    def _loc(self, kind: LocationKind, owner: str) -> str | None:
        return self.graph.of(owner, kind)

    def _own(self, kind: LocationKind, owner: str) -> str:
        return self.graph.owned(owner, kind)

    def check(self, state: State, action: Action) -> str | None:
        if location_of(state, ROBOT) is None:
            return f"the robot is at no location before {action}"
        return super().check(state, action)

    def check_move(self, state: State, target: str, here: str | None, local: bool = False) -> str | None:
        """``move_f`` along the graph, or ``move_local`` to a location near ``here`` (``local``)."""
        loc = self.graph.by_name.get(target)
        if loc is None or here is None:
            return f"unknown location {target}"
        if not local and target not in self.neighbours[here]:
            return f"{target} is not next to {here}"
        if local and (here, target) not in self.graph.near_to:
            return f"{here} is not near to {target}"
        held = self.carried(state)
        if held is not None and (held in things_in_assembly(state) or (not local and loc.reached_only_by_assembly)):
            return f"cannot move_f to {target} holding {held}"
        return None

    def check_pick_up(self, state: State, target: str, here: str | None) -> str | None:
        thing = self.part_of.get(target)
        if thing is None or thing in things_in_assembly(state):
            return f"cannot pick up {target}"
        return None if location_of(state, thing) == here else f"{thing} is not at {here}"

    def check_putdown(self, state: State, target: str, here: str | None) -> str | None:
        spot = self.graph.by_name[here or ""]
        own = spot.owner == self.carried(state) and spot.kind in (LocationKind.INPUT, LocationKind.TARGET)
        if spot.non_placement or not (own or spot.kind is LocationKind.TABLE):
            return f"cannot put {target} down at {here}"
        return None

    def check_own(self, state: State, action: Action) -> str | None:
        a = action.args
        here = location_of(state, ROBOT)
        held = self.carried(state)
        part = held_part(state, ROBOT)
        assembled = things_in_assembly(state)
        unaligned = misaligned_beams(state)
        if action.name == "move_local" and len(a) == 2:
            return self.check_move(state, a[1], here, local=True)
        if action.name.startswith("assemble_f_") and len(a) == 2:
            return self._check_assemble(action, here, held, assembled, unaligned)
        elif action.name == "fasten" and len(a) == 4:
            jm, jf, peg = a[1], a[2], a[3]
            c = _pinned_by(self.assembly, peg)
            if c is None or (c.male_joint, c.female_joint) != (jm, jf):
                return f"{peg} does not pin {jm} to {jf}"
            if held != peg or here != self._loc(LocationKind.APPROACH, peg):
                return f"{peg} is not held at its approach location"
            if not {c.male_beam, c.female_beam} <= assembled or {c.male_beam, c.female_beam} & unaligned:
                return f"{c.male_beam} and {c.female_beam} are not both assembled and aligned"
        elif action.name == "push" and len(a) == 2:
            if a[1] not in unaligned or part is not None or location_of(state, a[1]) != here:
                return f"cannot push {a[1]} from {here}"
        else:
            return f"unknown fine action {action}"
        return None

    def _check_assemble(self, action: Action, here: str | None, held: str | None,
                        assembled: set[str], unaligned: set[str]) -> str | None:
        joint = action.args[1]
        beam = _beam_with(self.assembly, joint)
        if beam is None or held != beam:
            return f"not holding the beam of {joint}"
        if unaligned:
            return f"misaligned beams first: {', '.join(sorted(unaligned))}"
        why = self.coarse.sequencing.why_not_placeable(beam, assembled)
        if why:
            return why
        seats, threads = self._seats(beam, assembled)
        approach = self._loc(LocationKind.APPROACH, beam)
        start = self._loc(LocationKind.THROUGH, beam) if threads else approach
        kind = action.name.removeprefix("assemble_f_")
        expected = {"through": (threads[:1], approach), "square": (seats[:1] if len(seats) == 1 else [], start),
                    "cap": (seats[:1] if len(seats) >= 2 else [], start),
                    "rotate": (seats[:1] if beam in self.needs_rotation else [],
                               self._loc(LocationKind.PREROTATE, beam))}.get(kind)
        if expected is None:
            return f"unknown assembly action {action.name}"
        joints, location = expected
        if joint not in joints:
            return f"{action.name} does not apply to joint {joint} of {beam} now"
        if here != location:
            return f"{action.name}({joint}) must start at {location}, robot is at {here}"
        return None

    def apply_own(self, state: State, action: Action) -> State:
        a = action.args
        if action.name == "move_local":
            return self.moved(state, a[1])
        s = set(state)

        def put(obj: str, where: str) -> None:
            nonlocal s
            s = moved_f(s, obj, where)

        if action.name.startswith("assemble_f_"):
            beam = self.assembly.beam_of_joint(a[1])
            assembled = things_in_assembly(state)
            seats, _ = self._seats(beam, assembled)
            kind = action.name.removeprefix("assemble_f_")
            if kind == "through" and seats:
                where = self._own(LocationKind.THROUGH, beam)
            elif kind == "square" and beam in self.needs_rotation:
                where = self._own(LocationKind.PREROTATE, beam)
            else:
                where = self._own(LocationKind.TARGET, beam)
                for other in assembled:
                    if other != self.assembly.base and other not in self.assembly.pegs:
                        s.add(misaligned(other))
                        put(other, f"near_{self._own(LocationKind.TARGET, other)}")
                s.add(in_assembly(beam))
            put(ROBOT, where)
            put(beam, where)
        elif action.name == "fasten":
            target = self._own(LocationKind.TARGET, a[3])
            s |= {fastened_f(a[1], a[2], a[3]), in_assembly(a[3])}
            s.discard(in_hand_f(ROBOT, a[3]))
            put(ROBOT, target)
            put(a[3], target)
        elif action.name == "push":
            target = self._own(LocationKind.TARGET, a[1])
            s.discard(misaligned(a[1]))
            put(ROBOT, target)
            put(a[1], target)
        return frozenset(s)
