"""Target poses of beams, joints and links, chained from the base by rigid transforms.

All beams lie in the plane of the base beam (the assembly frame: x along the base
beam from its first hole, z the peg axis). A beam's own frame has x along the beam
from its first hole, z its peg axis (reversed when ``flipped``) and y = z × x, the
side its female sockets face. A connection makes the two peg holes coincide; square
joints meet at 90°, an end socket takes the male from its open side, and angle
joints take whatever angle the beam's other connections impose.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from joinery.domains.beams.model.assembly import Assembly, Connection, FitKind
from joinery.errors import GeometryError
from joinery.se3 import Pose

log = logging.getLogger(__name__)

HOLE_TOLERANCE_MM = 1.0
"""Two peg holes closer than this are taken to meet."""
ANGLE_TOLERANCE_DEG = 0.5
SQUARE_DEG = 90.0
_MAX_TRIES = 10_000


@dataclass(frozen=True)
class Placement:
    """A beam in the assembly plane: first hole (mm), direction (rad), peg-axis sign."""

    origin_mm: tuple[float, float]
    theta: float
    z_sign: int

    @property
    def x_axis(self) -> np.ndarray:
        return np.array([math.cos(self.theta), math.sin(self.theta)])

    @property
    def y_axis(self) -> np.ndarray:
        return self.z_sign * np.array([-math.sin(self.theta), math.cos(self.theta)])

    def point(self, along_mm: float) -> np.ndarray:
        return np.asarray(self.origin_mm) + along_mm * self.x_axis

    def pose(self, along_mm: float = 0.0) -> Pose:
        """Frame at ``along_mm`` on the beam axis, in metres."""
        p = self.point(along_mm) / 1000.0
        x = np.array([*self.x_axis, 0.0])
        return Pose.from_axes(x, np.array([0.0, 0.0, float(self.z_sign)]), np.array([p[0], p[1], 0.0]))


@dataclass(frozen=True)
class AssemblyGeometry:
    """Solved target geometry, in the assembly frame (metres)."""

    placements: dict[str, Placement]
    beam_poses: dict[str, Pose]
    joint_poses: dict[str, Pose]
    link_poses: dict[str, Pose]
    connection_angles_deg: dict[str, float]
    prerotations: dict[str, Placement]
    """Beams inserted square and then rotated: their square placement before rotation."""
    warnings: tuple[str, ...] = ()


def solve_geometry(assembly: Assembly) -> AssemblyGeometry:
    """Place every beam from the base; raise ``GeometryError`` when the frame does not close."""
    warnings: list[str] = []
    base_flip = assembly.base in assembly.flipped
    signs = {b: (-1 if (b in assembly.flipped) != base_flip else 1) for b in assembly.components}
    start = {assembly.base: Placement((0.0, 0.0), 0.0, 1)}
    search = _Search(assembly, signs, warnings)
    placements = search.run(start)
    if placements is None:
        raise GeometryError(assembly.path, search.best_problems or ["the beams cannot be placed"])
    problems = _check_all(assembly, placements)
    if problems:
        raise GeometryError(assembly.path, problems)
    return _assemble_result(assembly, placements, warnings)


class _Search:
    """Depth-first placement: most constrained beam first, ambiguous choices backtracked."""

    def __init__(self, assembly: Assembly, signs: dict[str, int], warnings: list[str]):
        self.assembly = assembly
        self.signs = signs
        self.warnings = warnings
        self.tries = 0
        self.best_problems: list[str] = []
        self.best_depth = -1

    def run(self, placed: dict[str, Placement]) -> dict[str, Placement] | None:
        self.tries += 1
        if len(placed) == len(self.assembly.components) or self.tries > _MAX_TRIES:
            return placed if len(placed) == len(self.assembly.components) else None
        beam, options, problems = self._next(placed)
        if problems:
            if len(placed) > self.best_depth:
                self.best_depth, self.best_problems = len(placed), problems
            return None
        for option in options:
            result = self.run({**placed, beam: option})
            if result is not None:
                return result
        return None

    def _next(self, placed: dict[str, Placement]) -> tuple[str, list[Placement], list[str]]:
        ranked: list[tuple[int, str, list[Placement]]] = []
        for beam in self.assembly.components:
            if beam in placed:
                continue
            links = [c for c in self.assembly.connections_of(beam) if c.beam_of_other_side(beam) in placed]
            if not links:
                continue
            if len(links) >= 2:
                option, problems = self._from_two(beam, links, placed)
                if option is None:  # the geometry does not close (problems say why)
                    return beam, [], problems
                ranked.append((0, beam, [option]))
                continue
            options = self._from_one(beam, links[0], placed)
            if options is None:
                ranked.append((3, beam, [self._free_default(beam, links[0], placed)]))
            elif not options:
                return beam, [], [f"connection {links[0].name}: beam {beam} cannot meet "
                                  f"{links[0].beam_of_other_side(beam)} from the side its socket opens to"]
            else:
                ranked.append((len(options), beam, options))
        ranked.sort(key=lambda r: r[0])
        rank, beam, options = ranked[0]
        if rank == 3:
            self.warnings.append(f"{self.assembly.path}: the angle of beam {beam} is not fixed by its "
                                 f"connections; aligned with the base beam {self.assembly.base}")
        return beam, options, []

    def _hole(self, placement: Placement, joint: str) -> np.ndarray:
        return placement.point(self.assembly.joint(joint).position_mm)

    def _from_two(self, beam: str, links: list[Connection],
                  placed: dict[str, Placement]) -> tuple[Placement | None, list[str]]:
        """Place a beam from the two of its placed mates whose holes lie farthest apart on it."""
        holes = sorted(((self.assembly.joint(c.joint_of(beam)).position_mm,
                         self._hole(placed[c.beam_of_other_side(beam)], c.joint_of(c.beam_of_other_side(beam))), c)
                        for c in links), key=lambda h: h[0])
        (s1, q1, c1), (s2, q2, c2) = holes[0], holes[-1]
        along = s2 - s1
        gap = float(np.linalg.norm(q2 - q1))
        if along == 0 or abs(gap - along) > HOLE_TOLERANCE_MM:
            return None, [f"geometry does not close: beam {beam} has its joints {c1.joint_of(beam)} and "
                          f"{c2.joint_of(beam)} {along:.1f} mm apart, but their mates in {c1.name} and "
                          f"{c2.name} are {gap:.1f} mm apart"]
        direction = (q2 - q1) / along
        theta = math.atan2(direction[1], direction[0])
        origin = q1 - s1 * np.array([math.cos(theta), math.sin(theta)])
        return Placement((float(origin[0]), float(origin[1])), theta, self.signs[beam]), []

    def _from_one(self, beam: str, link: Connection, placed: dict[str, Placement]) -> list[Placement] | None:
        """Candidate placements from one connection; None when its angle is free."""
        other = link.beam_of_other_side(beam)
        pa = placed[other]
        male, female = self.assembly.joint(link.male_joint), self.assembly.joint(link.female_joint)
        if male.part.any_angle or female.part.any_angle:
            return None
        hole = self._hole(pa, link.joint_of(other))
        options = []
        for turn in (math.pi / 2, -math.pi / 2):
            theta = pa.theta + turn
            s = self.assembly.joint(link.joint_of(beam)).position_mm
            trial = Placement((0.0, 0.0), theta, self.signs[beam])
            origin = hole - s * trial.x_axis
            option = Placement((float(origin[0]), float(origin[1])), theta, self.signs[beam])
            placements = {**placed, beam: option}
            if not _socket_problem(self.assembly, link, placements):
                options.append(option)
        centre = np.mean([self._hole(p, j.name) for b, p in placed.items()
                          for j in self.assembly.beam(b).joints], axis=0)
        options.sort(key=lambda o: (_inward_score(self.assembly, beam, o, hole, centre),
                                    _facing_score(self.assembly, link, {**placed, beam: o})), reverse=True)
        return options

    def _free_default(self, beam: str, link: Connection, placed: dict[str, Placement]) -> Placement:
        other = link.beam_of_other_side(beam)
        hole = self._hole(placed[other], link.joint_of(other))
        s = self.assembly.joint(link.joint_of(beam)).position_mm
        origin = hole - s * np.array([1.0, 0.0])
        return Placement((float(origin[0]), float(origin[1])), 0.0, self.signs[beam])


def _male_direction(assembly: Assembly, link: Connection, placements: dict[str, Placement]) -> np.ndarray | None:
    """Direction the male beam extends away from the hole (None for a middle joint)."""
    beam = assembly.beam(link.male_beam)
    joint = beam.joint(link.male_joint)
    x = placements[link.male_beam].x_axis
    if beam.is_first(joint):
        return x
    if beam.is_last(joint):
        return -x
    return None


def _socket_problem(assembly: Assembly, link: Connection, placements: dict[str, Placement]) -> bool:
    """An end socket only takes the male from the side it opens to (its +y)."""
    if not assembly.joint(link.female_joint).part.is_end:
        return False
    d = _male_direction(assembly, link, placements)
    if d is None:
        return False
    return float(d @ placements[link.female_beam].y_axis) < 0.99


def _facing_score(assembly: Assembly, link: Connection, placements: dict[str, Placement]) -> float:
    """Prefer the male on the side the female's sockets face (a sound default)."""
    d = _male_direction(assembly, link, placements)
    if d is None:
        d = placements[link.male_beam].x_axis
    return float(d @ placements[link.female_beam].y_axis)


def _inward_score(assembly: Assembly, beam: str, option: Placement, hole: np.ndarray, centre: np.ndarray) -> float:
    """Prefer the beam's body on the side of the structure placed so far."""
    middle = option.point(assembly.beam(beam).span_mm / 2) - hole
    towards = centre - hole
    norm = float(np.linalg.norm(middle) * np.linalg.norm(towards))
    return round(float(middle @ towards) / norm, 6) if norm > 0 else 0.0


def connection_angle_deg(assembly: Assembly, link: Connection, placements: dict[str, Placement]) -> float:
    """Angle between the two beams' axes, 0..180 degrees."""
    a, b = placements[link.male_beam].x_axis, placements[link.female_beam].x_axis
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b)))))


def _check_all(assembly: Assembly, placements: dict[str, Placement]) -> list[str]:
    problems = []
    for link in assembly.connections:
        male = placements[link.male_beam].point(assembly.joint(link.male_joint).position_mm)
        female = placements[link.female_beam].point(assembly.joint(link.female_joint).position_mm)
        gap = float(np.linalg.norm(male - female))
        if gap > HOLE_TOLERANCE_MM:
            problems.append(f"geometry does not close: connection {link.name}: joints {link.male_joint} and "
                            f"{link.female_joint} are {gap:.1f} mm apart")
            continue
        angle = connection_angle_deg(assembly, link, placements)
        any_angle = assembly.joint(link.male_joint).part.any_angle or assembly.joint(link.female_joint).part.any_angle
        if not any_angle and abs(angle - SQUARE_DEG) > ANGLE_TOLERANCE_DEG:
            problems.append(f"connection {link.name}: square joints {link.male_joint} and {link.female_joint} "
                            f"meet at {angle:.1f} degrees")
        elif _socket_problem(assembly, link, placements):
            problems.append(f"connection {link.name}: {link.male_beam} meets the end socket {link.female_joint} "
                            f"from its closed side (check flipped=\"True\" on {link.female_beam} or {link.male_beam})")
    return problems


def _prerotation(assembly: Assembly, beam: str, placements: dict[str, Placement]) -> Placement | None:
    """Square placement of a beam that enters an angle joint at another angle, if any."""
    for link in assembly.connections_of(beam):
        if link.male_beam != beam or link.kind is not FitKind.INTO:
            continue
        if not assembly.joint(link.female_joint).part.any_angle:
            continue
        angle = connection_angle_deg(assembly, link, placements)
        if abs(angle - SQUARE_DEG) <= ANGLE_TOLERANCE_DEG:
            continue
        female = placements[link.female_beam]
        final = placements[beam]
        theta = max((female.theta + math.pi / 2, female.theta - math.pi / 2),
                    key=lambda t: math.cos(t - final.theta))
        s = assembly.joint(link.male_joint).position_mm
        hole = final.point(s)
        origin = hole - s * np.array([math.cos(theta), math.sin(theta)])
        return Placement((float(origin[0]), float(origin[1])), theta, final.z_sign)
    return None


def _assemble_result(assembly: Assembly, placements: dict[str, Placement], warnings: list[str]) -> AssemblyGeometry:
    beam_poses, joint_poses, link_poses = {}, {}, {}
    for beam in assembly.beams:
        placement = placements[beam.name]
        beam_poses[beam.name] = placement.pose()
        for joint in beam.joints:
            joint_poses[joint.name] = placement.pose(joint.position_mm)
        for link in beam.links:
            link_poses[link.name] = placement.pose(link.centre_mm)
    angles = {c.name: round(connection_angle_deg(assembly, c, placements), 3) for c in assembly.connections}
    prerotations = {}
    for name in assembly.movable:
        square = _prerotation(assembly, name, placements)
        if square is not None:
            prerotations[name] = square
    for w in warnings:
        log.warning("%s", w)
    return AssemblyGeometry(placements, beam_poses, joint_poses, link_poses, angles, prerotations, tuple(warnings))
