"""The beam task's transition systems in plain Python, independent of the ASP programs.

Used to validate every plan by replay: ``check`` says why an action cannot be
executed in a state (None when it can), ``apply`` returns the successor state and
``FineSystem.project`` maps a fine state onto its coarse state (bridge axioms).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from joinery.planners.result import Action, State

from .facts import ROBOT
from .locations import AREA_LINKS, ASSEMBLY_AREA, LocationGraph, LocationKind
from .model import Assembly, FitKind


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


def _holding(state: State) -> str | None:
    return next((f[2] for f in state if f[0] in ("in_hand", "in_hand_f") and f[1] == ROBOT), None)


def _value(state: State, name: str, obj: str) -> str | None:
    return next((f[2] for f in state if f[0] == name and f[1] == obj), None)


class AbstractSystem:
    """States are sets of in_assembly(B); the only action is assemble(B)."""

    def __init__(self, assembly: Assembly):
        self.sequencing = Sequencing(assembly)

    def check(self, state: State, action: Action) -> str | None:
        if action.name != "assemble" or len(action.args) != 1:
            return f"unknown abstract action {action}"
        return self.sequencing.why_not_placeable(action.args[0], {f[1] for f in state if f[0] == "in_assembly"})

    def apply(self, state: State, action: Action) -> State:
        return state | {("in_assembly", action.args[0])}


class CoarseSystem:
    """The coarse robot-task domain: move, pick_up, putdown, assemble, fasten, push."""

    def __init__(self, assembly: Assembly):
        self.assembly = assembly
        self.sequencing = Sequencing(assembly)
        self.adjacent = {(a, b) for a, b in AREA_LINKS} | {(b, a) for a, b in AREA_LINKS}
        self.pegs = {c.peg: c for c in assembly.connections}
        self.things = set(assembly.movable) | set(self.pegs)

    def _assembled(self, state: State) -> set[str]:
        return {f[1] for f in state if f[0] == "in_assembly"}

    def check(self, state: State, action: Action) -> str | None:
        a = action.args
        here = _value(state, "loc", ROBOT)
        held = _holding(state)
        assembled = self._assembled(state)
        misaligned = {f[1] for f in state if f[0] == "misaligned"}
        if action.name == "move":
            if (here, a[1]) not in self.adjacent:
                return f"{a[1]} is not next to {here}"
            if held in assembled:
                return f"holding {held}, which is in the assembly"
        elif action.name == "pick_up":
            if a[1] not in self.things or a[1] in assembled:
                return f"{a[1]} cannot be picked up"
            if held is not None:
                return f"already holding {held}"
            if _value(state, "loc", a[1]) != here:
                return f"{a[1]} is not at {here}"
        elif action.name == "putdown":
            if held != a[1]:
                return f"not holding {a[1]}"
            if here == ASSEMBLY_AREA and a[1] not in assembled:
                return f"{a[1]} cannot rest in the assembly area before it is assembled"
        elif action.name == "assemble":
            if held != a[1] or here != ASSEMBLY_AREA:
                return f"{a[1]} is not held in the assembly area"
            if misaligned:
                return f"misaligned beams first: {', '.join(sorted(misaligned))}"
            return self.sequencing.why_not_placeable(a[1], assembled)
        elif action.name == "fasten":
            male, female, peg = a[1], a[2], a[3]
            c = self.pegs.get(peg)
            if c is None or (c.male_beam, c.female_beam) != (male, female):
                return f"{peg} does not pin {male} to {female}"
            if held != peg or here != ASSEMBLY_AREA:
                return f"{peg} is not held in the assembly area"
            if not {male, female} <= assembled or {male, female} & misaligned:
                return f"{male} and {female} are not both assembled and aligned"
        elif action.name == "push":
            if a[1] not in misaligned or held is not None or here != ASSEMBLY_AREA:
                return f"cannot push {a[1]} (not misaligned, hand full or robot away)"
        else:
            return f"unknown coarse action {action}"
        return None

    def apply(self, state: State, action: Action) -> State:
        a = action.args
        s = set(state)
        held = _holding(state)
        if action.name == "move":
            for obj in [ROBOT] + ([held] if held else []):
                s = {f for f in s if not (f[0] == "loc" and f[1] == obj)} | {("loc", obj, a[1])}
        elif action.name == "pick_up":
            s.add(("in_hand", ROBOT, a[1]))
        elif action.name == "putdown":
            s.discard(("in_hand", ROBOT, a[1]))
        elif action.name == "assemble":
            for beam in self._assembled(state):
                if beam != self.assembly.base and beam not in self.pegs:
                    s.add(("misaligned", beam))
            s.add(("in_assembly", a[1]))
        elif action.name == "fasten":
            s |= {("fastened", a[1], a[2], a[3]), ("in_assembly", a[3])}
            s.discard(("in_hand", ROBOT, a[3]))
        elif action.name == "push":
            s.discard(("misaligned", a[1]))
        return frozenset(s)


class FineSystem:
    """The fine refinement over the location graph; ``project`` gives the coarse state."""

    def __init__(self, assembly: Assembly, graph: LocationGraph, needs_rotation: frozenset[str]):
        self.assembly, self.graph, self.needs_rotation = assembly, graph, needs_rotation
        self.coarse = CoarseSystem(assembly)
        self.part_of = {graph.grasp_links[b]: b for b in assembly.movable} | {p: p for p in self.coarse.pegs}
        self.joint_beam = {j.name: b.name for b in assembly.beams for j in b.joints}
        self.neighbours = {l.name: set(graph.neighbours(l.name)) for l in graph.locations}

    def project(self, state: State) -> State:
        out = set()
        for f in state:
            if f[0] == "loc_f":
                out.add(("loc", f[1], self.graph.by_name[f[2]].area))
            elif f[0] == "in_hand_f":
                out.add(("in_hand", f[1], self.part_of[f[2]]))
            elif f[0] == "fastened_f":
                out.add(("fastened", self.joint_beam[f[1]], self.joint_beam[f[2]], f[3]))
            else:
                out.add(f)
        return frozenset(out)

    def _seats(self, beam: str, assembled: set[str]) -> tuple[list[str], list[str]]:
        seats, threads = [], []
        for c in self.assembly.connections_of(beam):
            if c.beam_of_other_side(beam) in assembled:
                (threads if c.kind is FitKind.THROUGH else seats).append(c.joint_of(beam))
        return sorted(seats), sorted(threads)

    def _loc(self, kind: LocationKind, owner: str) -> str | None:
        return self.graph.of(owner, kind)

    def check(self, state: State, action: Action) -> str | None:
        a = action.args
        here = _value(state, "loc_f", ROBOT)
        part = _holding(state)
        held = self.part_of.get(part) if part else None
        assembled = {f[1] for f in state if f[0] == "in_assembly"}
        misaligned = {f[1] for f in state if f[0] == "misaligned"}
        loc = self.graph.by_name.get(a[1]) if len(a) > 1 else None
        if action.name in ("move_f", "move_local"):
            if loc is None:
                return f"unknown location {a[1]}"
            if action.name == "move_f" and a[1] not in self.neighbours[here]:
                return f"{a[1]} is not next to {here}"
            if action.name == "move_local" and (here, a[1]) not in self.graph.near_to:
                return f"{here} is not near to {a[1]}"
            if held is not None and (held in assembled or (action.name == "move_f" and loc.reached_only_by_assembly)):
                return f"cannot move_f to {a[1]} holding {held}"
        elif action.name == "pick_up_f":
            thing = self.part_of.get(a[1])
            if thing is None or part is not None or thing in assembled:
                return f"cannot pick up {a[1]}"
            if _value(state, "loc_f", thing) != here:
                return f"{thing} is not at {here}"
        elif action.name == "putdown_f":
            spot = self.graph.by_name[here]
            own = spot.owner == held and spot.kind in (LocationKind.INPUT, LocationKind.TARGET)
            if part != a[1] or spot.non_placement or not (own or spot.kind is LocationKind.TABLE):
                return f"cannot put {a[1]} down at {here}"
        elif action.name.startswith("assemble_f_"):
            return self._check_assemble(action, here, held, assembled, misaligned)
        elif action.name == "fasten":
            jm, jf, peg = a[1], a[2], a[3]
            c = self.coarse.pegs.get(peg)
            if c is None or (c.male_joint, c.female_joint) != (jm, jf):
                return f"{peg} does not pin {jm} to {jf}"
            if held != peg or here != self._loc(LocationKind.APPROACH, peg):
                return f"{peg} is not held at its approach location"
            if not {c.male_beam, c.female_beam} <= assembled or {c.male_beam, c.female_beam} & misaligned:
                return f"{c.male_beam} and {c.female_beam} are not both assembled and aligned"
        elif action.name == "push":
            if a[1] not in misaligned or part is not None or _value(state, "loc_f", a[1]) != here:
                return f"cannot push {a[1]} from {here}"
        else:
            return f"unknown fine action {action}"
        return None

    def _check_assemble(self, action: Action, here: str | None, held: str | None,
                        assembled: set[str], misaligned: set[str]) -> str | None:
        joint = action.args[1]
        beam = self.joint_beam.get(joint)
        if beam is None or held != beam:
            return f"not holding the beam of {joint}"
        if misaligned:
            return f"misaligned beams first: {', '.join(sorted(misaligned))}"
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

    def apply(self, state: State, action: Action) -> State:
        a = action.args
        s = set(state)
        part = _holding(state)
        held = self.part_of.get(part) if part else None

        def put(obj: str, where: str) -> None:
            nonlocal s
            s = {f for f in s if not (f[0] == "loc_f" and f[1] == obj)} | {("loc_f", obj, where)}

        if action.name in ("move_f", "move_local"):
            put(ROBOT, a[1])
            if held:
                put(held, a[1])
        elif action.name == "pick_up_f":
            s.add(("in_hand_f", ROBOT, a[1]))
        elif action.name == "putdown_f":
            s.discard(("in_hand_f", ROBOT, a[1]))
        elif action.name.startswith("assemble_f_"):
            beam = self.joint_beam[a[1]]
            assembled = {f[1] for f in state if f[0] == "in_assembly"}
            seats, _ = self._seats(beam, assembled)
            kind = action.name.removeprefix("assemble_f_")
            if kind == "through" and seats:
                where = self._loc(LocationKind.THROUGH, beam)
            elif kind == "square" and beam in self.needs_rotation:
                where = self._loc(LocationKind.PREROTATE, beam)
            else:
                where = self._loc(LocationKind.TARGET, beam)
                for other in assembled:
                    if other != self.assembly.base and other not in self.coarse.pegs:
                        s.add(("misaligned", other))
                        put(other, f"near_{self._loc(LocationKind.TARGET, other)}")
                s.add(("in_assembly", beam))
            put(ROBOT, where)  # type: ignore[arg-type]
            put(beam, where)  # type: ignore[arg-type]
        elif action.name == "fasten":
            target = self._loc(LocationKind.TARGET, a[3])
            s |= {("fastened_f", a[1], a[2], a[3]), ("in_assembly", a[3])}
            s.discard(("in_hand_f", ROBOT, a[3]))
            put(ROBOT, target)  # type: ignore[arg-type]
            put(a[3], target)  # type: ignore[arg-type]
        elif action.name == "push":
            target = self._loc(LocationKind.TARGET, a[1])
            s.discard(("misaligned", a[1]))
            put(ROBOT, target)  # type: ignore[arg-type]
            put(a[1], target)  # type: ignore[arg-type]
        return frozenset(s)
