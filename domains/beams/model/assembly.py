"""The beam task as frozen values: beams made of joints and links, and assemblies.

Lengths are in millimetres along the beam axis, measured from the peg hole of the
beam's first joint (the chain order of the beam-set XML).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from functools import cached_property

from .parts import PartType

ROBOT = "rob0"
"""The robot's name in the model and in every layer's facts (no beam or peg may take it)."""


@dataclass(frozen=True)
class Joint:
    """A joint part of a beam; ``position_mm`` is its peg hole along the beam axis."""

    name: str
    beam: str
    part: PartType
    index: int
    position_mm: float
    marker: int | None = None


@dataclass(frozen=True)
class Link:
    """A length of extrusion between two joints; ``centre_mm`` along the beam axis."""

    name: str
    beam: str
    length_mm: float
    index: int
    centre_mm: float


@dataclass(frozen=True)
class Beam:
    """A beam: its chain of parts (joint, link, joint, ...) in order."""

    name: str
    parts: tuple[Joint | Link, ...]

    @property
    def joints(self) -> tuple[Joint, ...]:
        return tuple(p for p in self.parts if isinstance(p, Joint))

    @property
    def links(self) -> tuple[Link, ...]:
        return tuple(p for p in self.parts if isinstance(p, Link))

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"beam {self.name} has no joint {name}")

    @property
    def span_mm(self) -> float:
        """Distance between the first and the last peg hole."""
        return self.joints[-1].position_mm

    def is_first(self, joint: Joint) -> bool:
        return joint.index == 0

    def is_last(self, joint: Joint) -> bool:
        return joint.index == len(self.parts) - 1


def layout_chain(name: str, chain: list[tuple[str, PartType | float, int | None]]) -> Beam:
    """Build a beam from its ordered chain: (name, part type or link length, marker).

    Offsets: an end joint adds its offset once (hole to link end), a middle joint on
    both sides; the first hole is at 0.
    """
    parts: list[Joint | Link] = []
    cursor = 0.0
    for index, (part_name, kind, marker) in enumerate(chain):
        if isinstance(kind, PartType):
            if index > 0:
                cursor += kind.offset_mm
            parts.append(Joint(part_name, name, kind, index, round(cursor, 6), marker))
            if index < len(chain) - 1:
                cursor += kind.offset_mm
        else:
            parts.append(Link(part_name, name, float(kind), index, round(cursor + kind / 2, 6)))
            cursor += kind
    return Beam(name, tuple(parts))


@dataclass(frozen=True)
class BeamSet:
    """The beams of one beam-set file, by name."""

    path: str
    beams: tuple[Beam, ...]
    warnings: tuple[str, ...] = field(default=(), compare=False)

    @cached_property
    def by_name(self) -> dict[str, Beam]:
        return {b.name: b for b in self.beams}


class FitKind(Enum):
    """How the male beam of a connection meets the female beam."""

    INTO = "fits_into"  #: the male end goes into the female joint
    THROUGH = "fits_through"  #: the male beam passes through the female joint


@dataclass(frozen=True)
class Connection:
    """Two joints pinned by one peg; the male side goes into/through the female side."""

    name: str
    male_beam: str
    male_joint: str
    female_beam: str
    female_joint: str
    kind: FitKind
    peg: str

    def beam_of_other_side(self, beam: str) -> str:
        return self.female_beam if beam == self.male_beam else self.male_beam

    def joint_of(self, beam: str) -> str:
        return self.male_joint if beam == self.male_beam else self.female_joint

    @property
    def beams(self) -> tuple[str, str]:
        return (self.male_beam, self.female_beam)


@dataclass(frozen=True)
class Assembly:
    """A goal assembly: its beams (base first in component order), flips and connections."""

    name: str
    path: str
    beamset: BeamSet
    components: tuple[str, ...]
    base: str
    flipped: frozenset[str]
    connections: tuple[Connection, ...]
    warnings: tuple[str, ...] = field(default=(), compare=False)

    def beam(self, name: str) -> Beam:
        return self.beamset.by_name[name]

    @property
    def beams(self) -> tuple[Beam, ...]:
        return tuple(self.beam(n) for n in self.components)

    @property
    def movable(self) -> tuple[str, ...]:
        """Beams the robot must place (all but the base)."""
        return tuple(n for n in self.components if n != self.base)

    @property
    def pegs(self) -> tuple[str, ...]:
        return tuple(c.peg for c in self.connections)

    def connections_of(self, beam: str) -> tuple[Connection, ...]:
        return tuple(c for c in self.connections if beam in c.beams)

    @cached_property
    def _joints(self) -> dict[str, tuple[Beam, Joint]]:
        return {j.name: (b, j) for b in self.beams for j in b.joints}

    @cached_property
    def _peg_connections(self) -> dict[str, Connection]:
        return {c.peg: c for c in self.connections}

    def joint(self, name: str) -> Joint:
        """The joint named ``name`` (``KeyError`` naming the assembly when there is none)."""
        try:
            return self._joints[name][1]
        except KeyError:
            raise KeyError(f"assembly {self.name} has no joint {name}") from None

    def beam_of_joint(self, joint: str) -> str:
        """The name of the beam that has the joint ``joint``."""
        try:
            return self._joints[joint][0].name
        except KeyError:
            raise KeyError(f"assembly {self.name} has no joint {joint}") from None

    def connection_of_peg(self, peg: str) -> Connection:
        """The connection the peg ``peg`` fastens."""
        try:
            return self._peg_connections[peg]
        except KeyError:
            raise KeyError(f"{peg} is the peg of no connection of assembly {self.name}") from None
