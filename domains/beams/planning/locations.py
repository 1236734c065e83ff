"""The location graph of thesis 4.2.1: coarse areas refined into fine locations.

Every movable object gets an input location; every object to assemble gets approach
and target locations (plus through / prerotate where its joints need them); every
object location gets a ``near_`` location for ``move_local``; the ``above_*``
waypoints join the areas. Poses are gripper poses in the world frame (metres),
gripper z pointing down.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from functools import cached_property

import numpy as np

from joinery.domains.beams.model.assembly import Assembly, Connection, FitKind
from joinery.domains.beams.model.geometry import AssemblyGeometry, Placement
from joinery.se3 import Pose

INPUT_AREA, INTERMEDIATE_AREA, ASSEMBLY_AREA = "input_area", "intermediate_area", "assembly_area"
AREAS = (INPUT_AREA, INTERMEDIATE_AREA, ASSEMBLY_AREA)
AREA_LINKS = ((INTERMEDIATE_AREA, INPUT_AREA), (INTERMEDIATE_AREA, ASSEMBLY_AREA))
"""Coarse next_to: the robot crosses the intermediate area between input and assembly."""


def area_distance(a: str, b: str) -> int:
    """Moves between two coarse areas along AREA_LINKS."""
    reached, frontier, hops = {a}, {a}, 0
    while b not in reached:
        frontier = {y for x in frontier for link in AREA_LINKS if x in link for y in link} - reached
        reached |= frontier
        hops += 1
    return hops


class LocationKind(Enum):
    """What a fine location is for."""

    ABOVE = "above"  #: clear waypoint above an area (non-placement)
    TABLE = "table"  #: free spot on the intermediate table
    INPUT = "input"  #: where an object is presented
    APPROACH = "approach"  #: pre-assembly pose (non-placement)
    TARGET = "target"  #: final pose of an object in the assembly
    THROUGH = "through"  #: beam passed through a female joint, not yet seated (non-placement)
    PREROTATE = "prerotate"  #: beam seated square before rotating to its angle (non-placement)
    NEAR = "near"  #: anywhere around a location beyond its tolerance (non-placement)


_NON_PLACEMENT = {LocationKind.ABOVE, LocationKind.APPROACH, LocationKind.THROUGH,
                  LocationKind.PREROTATE, LocationKind.NEAR}
_ASSEMBLY_ONLY = {LocationKind.TARGET, LocationKind.THROUGH, LocationKind.PREROTATE}


@dataclass(frozen=True)
class Location:
    """One node of the graph: ``owner`` is the object it belongs to (None: shared)."""

    name: str
    kind: LocationKind
    area: str
    pose: Pose
    owner: str | None = None
    nominal: str | None = None
    """For a near location: the location it surrounds."""

    @property
    def non_placement(self) -> bool:
        return self.kind in _NON_PLACEMENT

    @property
    def reached_only_by_assembly(self) -> bool:
        """move_f may not enter it while holding something (assembly actions do)."""
        return self.kind in _ASSEMBLY_ONLY


@dataclass(frozen=True)
class Layout:
    """Where things are on the table, world frame (metres)."""

    assembly_origin: tuple[float, float, float] = (-0.13, -0.66, 0.0)
    """First hole of the base beam: keeps every assembly location within the Panda's reach."""
    input_origin: tuple[float, float, float] = (0.20, 0.22, 0.0)
    input_pitch: float = 0.05
    peg_origin: tuple[float, float, float] = (0.30, 0.12, 0.0)
    peg_pitch: float = 0.03
    pegs_per_row: int = 10
    table_origin: tuple[float, float, float] = (-0.05, 0.45, 0.0)
    table_spots: int = 2
    clearance: float = 0.06
    """Approach distance before an insertion (m)."""
    above_height: float = 0.25
    near_tolerance: float = 0.01
    """A pose farther than this from a location is only near to it (m)."""


@dataclass(frozen=True)
class LocationGraph:
    """Locations, symmetric next_to edges and one-way near_to relations."""

    locations: tuple[Location, ...]
    next_to: frozenset[tuple[str, str]]
    near_to: frozenset[tuple[str, str]]
    grasp_links: dict[str, str] = field(default_factory=dict)
    """Beam → the link the gripper holds it by."""
    object_poses: dict[tuple[str, str], Pose] = field(default_factory=dict)
    """(object, location) → the object's own pose (beam frame or peg) there."""

    @cached_property
    def by_name(self) -> dict[str, Location]:
        return {loc.name: loc for loc in self.locations}

    def neighbours(self, name: str) -> tuple[str, ...]:
        return tuple(sorted({b for a, b in self.next_to if a == name} | {a for a, b in self.next_to if b == name}))

    def of(self, owner: str, kind: LocationKind) -> str | None:
        """The location of this kind that ``owner`` has, or None when it has none."""
        for loc in self.locations:
            if loc.owner == owner and loc.kind is kind:
                return loc.name
        return None

    def owned(self, owner: str, kind: LocationKind) -> str:
        """The location of this kind that ``owner`` must have (``KeyError`` naming both when it has none)."""
        name = self.of(owner, kind)
        if name is None:
            raise KeyError(f"{owner} has no {kind.value} location")
        return name


def location_name(kind: LocationKind, owner: str) -> str:
    prefix = {LocationKind.INPUT: "in", LocationKind.APPROACH: "app", LocationKind.TARGET: "tgt",
              LocationKind.THROUGH: "thru", LocationKind.PREROTATE: "prerot"}[kind]
    return f"{prefix}_{owner}"


def grasp_link(assembly: Assembly, beam: str) -> str:
    """The link nearest the beam's middle (first in chain order on a tie)."""
    b = assembly.beam(beam)
    return min(b.links, key=lambda link: (round(abs(link.centre_mm - b.span_mm / 2), 3), link.index)).name


def build_location_graph(assembly: Assembly, geometry: AssemblyGeometry, layout: Layout | None = None) -> LocationGraph:
    """Derive every location, its pose and its edges from the solved geometry."""
    layout = layout or Layout()
    builder = _Builder(assembly, geometry, layout)
    return builder.build()


class _Builder:
    def __init__(self, assembly: Assembly, geometry: AssemblyGeometry, layout: Layout):
        self.assembly, self.geometry, self.layout = assembly, geometry, layout
        self.world = Pose.translation_only(*layout.assembly_origin)
        self.locations: list[Location] = []
        self.edges: set[tuple[str, str]] = set()
        self.object_poses: dict[tuple[str, str], Pose] = {}
        self.grasps = {b: grasp_link(assembly, b) for b in assembly.components}

    def add(self, name: str, kind: LocationKind, area: str, pose: Pose, owner: str | None = None) -> str:
        self.locations.append(Location(name, kind, area, pose, owner))
        return name

    def link(self, a: str, b: str) -> None:
        self.edges.add((min(a, b), max(a, b)))

    def build(self) -> LocationGraph:
        down = Pose.from_axes(np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), np.zeros(3))
        above = {}
        for area, origin in ((INPUT_AREA, self.layout.input_origin), (INTERMEDIATE_AREA, self.layout.table_origin),
                             (ASSEMBLY_AREA, self.layout.assembly_origin)):
            spot = Pose.translation_only(origin[0], origin[1], origin[2] + self.layout.above_height) @ down
            above[area] = self.add(f"above_{area}", LocationKind.ABOVE, area, spot)
        for a, b in AREA_LINKS:
            self.link(above[a], above[b])
        for i in range(self.layout.table_spots):
            o = self.layout.table_origin
            spot = Pose.translation_only(o[0], o[1] - i * 0.1, o[2] + 0.01) @ down
            self.link(self.add(f"table_{i + 1}", LocationKind.TABLE, INTERMEDIATE_AREA, spot), above[INTERMEDIATE_AREA])
        for index, beam in enumerate(self.assembly.movable):
            self._beam(beam, index, above)
        base_target = location_name(LocationKind.TARGET, self.assembly.base)
        self.add(base_target, LocationKind.TARGET, ASSEMBLY_AREA,
                 self._grip(self.assembly.base, self.geometry.placements[self.assembly.base]), self.assembly.base)
        self.object_poses[(self.assembly.base, base_target)] = self.world @ self.geometry.beam_poses[self.assembly.base]
        for index, connection in enumerate(self.assembly.connections):
            self._peg(connection.peg, connection.female_joint, index, above)
        near = self._near_locations()
        return LocationGraph(tuple(self.locations), frozenset(self.edges), frozenset(near), self.grasps,
                             self.object_poses)

    def _grasp_centre_mm(self, beam: str) -> float:
        """Where along the beam the gripper holds it: the centre of its grasp link (mm)."""
        return next(link for link in self.assembly.beam(beam).links if link.name == self.grasps[beam]).centre_mm

    def _grip(self, beam: str, placement: Placement) -> Pose:
        frame = self.world @ placement.pose(self._grasp_centre_mm(beam))
        x = frame.axis(0)
        return Pose.from_axes(x, np.array([0, 0, -1.0]), frame.position + np.array([0, 0, 0.01]))

    def _beam(self, beam: str, index: int, above: dict[str, str]) -> None:
        o = self.layout.input_origin
        # presented the way up it goes in: a rigid grasp cannot turn a flipped beam over
        input_placement = Placement((0.0, 0.0), 0.0, self.geometry.placements[beam].z_sign)
        input_world = Pose.translation_only(o[0], o[1] + index * self.layout.input_pitch, o[2])
        frame = input_world @ input_placement.pose(0)
        centre = self._grasp_centre_mm(beam) / 1000
        grip_in = Pose.from_axes(np.array([1.0, 0, 0]), np.array([0, 0, -1.0]),
                                 frame.position + np.array([centre, 0, 0.01]))
        name_in = self.add(location_name(LocationKind.INPUT, beam), LocationKind.INPUT, INPUT_AREA, grip_in, beam)
        self.link(name_in, above[INPUT_AREA])
        self.object_poses[(beam, name_in)] = frame
        placement = self.geometry.placements[beam]
        target = self._grip(beam, placement)
        name_tgt = self.add(location_name(LocationKind.TARGET, beam), LocationKind.TARGET, ASSEMBLY_AREA, target, beam)
        self.object_poses[(beam, name_tgt)] = self.world @ self.geometry.beam_poses[beam]
        away, run_up = self._approach(beam, placement)
        approach = target.shifted(np.array([*away, 0.0]) * (run_up + self.layout.clearance) + np.array([0, 0, 0.02]))
        name_app = self.add(location_name(LocationKind.APPROACH, beam), LocationKind.APPROACH, ASSEMBLY_AREA,
                            approach, beam)
        self.link(name_app, above[ASSEMBLY_AREA])
        self.link(name_app, name_tgt)
        if any(c.kind is FitKind.THROUGH for c in self.assembly.connections_of(beam)):
            through = target.shifted(np.array([*away, 0.0]) * self.layout.clearance * 0.4)
            name = self.add(location_name(LocationKind.THROUGH, beam), LocationKind.THROUGH, ASSEMBLY_AREA,
                            through, beam)
            self.link(name, name_app)
            self.link(name, name_tgt)
        if beam in self.geometry.prerotations:
            square = self.geometry.prerotations[beam]
            name = self.add(location_name(LocationKind.PREROTATE, beam), LocationKind.PREROTATE, ASSEMBLY_AREA,
                            self._grip(beam, square), beam)
            self.object_poses[(beam, name)] = self.world @ square.pose()
            self.link(name, name_app)
            self.link(name, name_tgt)

    def _approach(self, beam: str, placement: Placement) -> tuple[np.ndarray, float]:
        """Unit vector (assembly plane) from the target towards the approach pose, and how
        far (m) the beam must travel along it before the insertion itself begins."""
        b = self.assembly.beam(beam)
        connections = self.assembly.connections_of(beam)
        for c in connections:
            if c.male_beam == beam and c.kind is FitKind.INTO:
                joint = b.joint(c.male_joint)
                return (placement.x_axis if b.is_first(joint) else -placement.x_axis), 0.0
        threads = [c for c in connections if c.female_beam == beam and c.kind is FitKind.THROUGH]
        if threads and len(threads) == len(connections):
            return self._thread(threads[0])
        if any(c.female_beam == beam for c in connections):
            return -placement.y_axis, 0.0
        return placement.x_axis, 0.0

    def _thread(self, link: Connection) -> tuple[np.ndarray, float]:
        """A cross piece slides onto its carrier over the carrier's end away from the base."""
        carrier = self.assembly.beam(link.male_beam)
        placement = self.geometry.placements[carrier.name]
        hole = carrier.joint(link.male_joint).position_mm
        ends = {carrier.joints[0].name: -1.0, carrier.joints[-1].name: 1.0}
        depth = {self.assembly.base: 0}  # hops from the base
        frontier = [self.assembly.base]
        while frontier:
            beam = frontier.pop(0)
            for c in self.assembly.connections_of(beam):
                other = c.beam_of_other_side(beam)
                if other not in depth:
                    depth[other] = depth[beam] + 1
                    frontier.append(other)

        def remoteness(end: str) -> int:
            mates = [c.beam_of_other_side(carrier.name) for c in self.assembly.connections_of(carrier.name)
                     if c.joint_of(carrier.name) == end]
            return max((depth.get(m, 0) for m in mates), default=len(self.assembly.components))

        free = max(ends, key=remoteness)
        distance = abs(carrier.joint(free).position_mm - hole) / 1000.0
        return ends[free] * placement.x_axis, distance

    def _peg(self, peg: str, joint: str, index: int, above: dict[str, str]) -> None:
        o, pitch, row = self.layout.peg_origin, self.layout.peg_pitch, self.layout.pegs_per_row
        spot = Pose.from_axes(np.array([1.0, 0, 0]), np.array([0, 0, -1.0]),
                              np.array([o[0] + (index % row) * pitch, o[1] - (index // row) * pitch, o[2] + 0.03]))
        name_in = self.add(location_name(LocationKind.INPUT, peg), LocationKind.INPUT, INPUT_AREA, spot, peg)
        self.link(name_in, above[INPUT_AREA])
        self.object_poses[(peg, name_in)] = Pose.translation_only(*(spot.position - np.array([0, 0, 0.03])))
        hole = (self.world @ self.geometry.joint_poses[joint]).position
        target = Pose.from_axes(np.array([1.0, 0, 0]), np.array([0, 0, -1.0]), hole + np.array([0, 0, 0.03]))
        name_tgt = self.add(location_name(LocationKind.TARGET, peg), LocationKind.TARGET, ASSEMBLY_AREA, target, peg)
        self.object_poses[(peg, name_tgt)] = Pose.translation_only(*hole)
        name_app = self.add(location_name(LocationKind.APPROACH, peg), LocationKind.APPROACH, ASSEMBLY_AREA,
                            target.shifted(np.array([0, 0, self.layout.clearance])), peg)
        self.link(name_app, above[ASSEMBLY_AREA])
        self.link(name_app, name_tgt)

    def _near_locations(self) -> set[tuple[str, str]]:
        near: set[tuple[str, str]] = set()
        for loc in list(self.locations):
            if loc.kind is LocationKind.ABOVE:
                continue
            name = f"near_{loc.name}"
            self.locations.append(Location(name, LocationKind.NEAR, loc.area, loc.pose, loc.owner, loc.name))
            near.add((name, loc.name))
            for a, b in list(self.edges):
                if loc.name in (a, b):
                    self.link(name, b if a == loc.name else a)
        return near
