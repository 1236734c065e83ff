"""``SimWorld``: the simulated cell of an execution, on the ``Physics`` facade it owns.

The world is built from a ``BeamTask`` and rebuilt per seed (``resetSimulation``
and loading everything again), which makes it repeat exactly: the same seed and
the same commands give the same trajectory of every body. Bodies are addressed by
name: the beams and pegs of the task, ``"panda"`` and ``"table"``.

World frame: robot base at the origin, z up, metres; the table top is the plane
z = 0. Poses are those of the things' own frames (see ``skills.sim.scene``), so
they compare directly with ``LocationGraph.object_poses``.

What stands for what: a grasp is a fixed constraint between the grasp target and
the object, made only when both fingers touch the object (or are within
``GRASP_TOLERANCE`` of it); while held, the object does not collide with the
robot. Beams and pegs at rest fall asleep (``Physics.allow_sleep``), so nothing
creeps over a long run. An inserted beam is held by a "seat" standing for the friction
of its engaged joints (the assembly is fixed on the table by its base beam): a fixed
constraint that holds it with at most ``SEAT_HOLD`` and slips under more, so that a
collision (a clumsy insertion, a knock, ``knock``) moves the beam and it stays where it
was moved: after every control period a seat whose beam has left its anchor by more
than ``SLIP`` is anchored where the beam now is. A fastened peg pins the two beams of
its connection rigidly. Beams
that share a connection never collide (their joint blocks interlock by design),
nor do pegs with the beams of their own connection: whether a peg passes its
hole is decided geometrically (``peg_state``), and a peg that misses it meets a
virtual surface (``hole_reaction``).
"""

from __future__ import annotations

import logging
import math
import time as _time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from joinery.domains.beams.model.assembly import Connection
from joinery.domains.beams.planning.locations import LocationKind
from joinery.errors import SimulationError
from joinery.se3 import Pose
from joinery.skills.sim.cell import PandaCell
from joinery.skills.sim.gripper import GRASP_TOLERANCE, Gripper
from joinery.skills.sim.panda import Panda
from joinery.skills.sim.physics import Contact, Physics
from joinery.skills.sim.settings import SimSettings

from .scene import (
    AXIS_HEIGHT,
    HOLE_CLEARANCE,
    PROFILE,
    Body,
    create_beam,
    create_peg,
    create_table,
    touching_beams,
)

if TYPE_CHECKING:
    from joinery.domains.beams.planning.task import BeamTask

log = logging.getLogger(__name__)

ROBOT = "panda"
TABLE = "table"
SURFACE_STIFFNESS = 5000.0
"""Stiffness of the virtual surface a peg meets beside its hole (N/m)."""
HOLE_CAPTURE = 0.010
"""A peg farther than this (m) from its hole axis is not at its hole at all."""
PIN_FORCE = 2000.0
"""Force (N) a fastened peg holds its connection's beams together with."""
SEAT_HOLD = 60.0
"""Force (N) a seat holds its beam with before its joints slip: twenty times a beam's weight,
above the insertion's contact stop (40 N), below the hand's grasp (500 N)."""
SLIP = 2e-4
"""A seated beam this far (m, or this many radians) from its seat's anchor has slipped."""
_SLIP_COS = math.cos(SLIP / 2)
"""A unit quaternion this close (|dot|) to the anchor's is turned by less than ``SLIP`` radians."""
KNOCK_FORCE = 200.0
"""Most force (N) a knock drives a beam with: over three times the seat's hold."""
KNOCK_TIME = 0.1
"""How long a knock drives its beam (s)."""


@dataclass
class Seat:
    """A seated beam's body and constraint, and the centre-of-mass position and orientation
    (pybullet's tuples, read every control period) it holds the beam at."""

    uid: int
    constraint: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


@dataclass(frozen=True)
class PegState:
    """A peg against its hole: ``depth`` below the beams' top surface (m, negative
    above it), ``lateral_error`` from the farther of the two hole axes (m)."""

    depth: float
    lateral_error: float
    clearance: float = HOLE_CLEARANCE

    @property
    def in_hole(self) -> bool:
        return self.lateral_error <= self.clearance

    @property
    def blocked(self) -> bool:
        """Pressed into the surface beside the hole."""
        return self.depth > 0 and not self.in_hole and self.lateral_error <= HOLE_CAPTURE


class SimWorld(PandaCell):
    """The simulated cell for one task and one seed."""

    def __init__(self, task: BeamTask, settings: SimSettings = SimSettings(), seed: int = 0):
        started = _time.perf_counter()
        self.task = task
        self.sim = settings
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.physics = Physics(gui=settings.gui, time_step=settings.time_step,
                               solver_iterations=settings.solver_iterations)
        """The pybullet world; bodies in it are named like the world's things."""
        self.bodies: dict[str, Body] = {}
        try:
            self._add(create_table(self.physics, TABLE))
            self.panda = Panda(self.physics, finger_gap=settings.finger_gap, name=ROBOT,
                               visuals=settings.robot_visuals)
            self.gripper = Gripper(self.physics, self.panda, ROBOT)
            self._add(Body(ROBOT, "robot", self.panda.uid))
            self._build_beams()
            self._build_pegs()
            for thing in (*task.assembly.components, *task.assembly.pegs):
                self.physics.allow_sleep(thing)
            self._filter_connections()
            self._warn_overlaps()
        except BaseException:
            self.close()
            raise
        self._start_clock()
        self._seats: dict[str, Seat] = {}
        self._pins: dict[str, tuple[int, ...]] = {}
        log.info("world for %s (seed %d): %d beams, %d pegs in %.3f s", task.name, seed,
                 len(task.assembly.components), len(task.assembly.pegs), _time.perf_counter() - started)

    # -- building -------------------------------------------------------------
    def _add(self, body: Body) -> None:
        self.bodies[body.name] = body

    def _jitter(self, pose: Pose) -> Pose:
        if self.sim.input_jitter <= 0:
            return pose
        dx, dy = self.rng.uniform(-self.sim.input_jitter, self.sim.input_jitter, 2)
        return pose.shifted(np.array([dx, dy, 0.0]))

    def _build_beams(self) -> None:
        assembly, graph, geometry = self.task.assembly, self.task.graph, self.task.geometry
        for name in assembly.components:
            z_sign = geometry.placements[name].z_sign
            if name == assembly.base:
                pose = graph.object_poses[(name, graph.owned(name, LocationKind.TARGET))]
            else:
                pose = self._jitter(graph.object_poses[(name, graph.owned(name, LocationKind.INPUT))])
            self._add(create_beam(self.physics, assembly.beam(name), pose, z_sign, name == assembly.base))

    def _build_pegs(self) -> None:
        graph = self.task.graph
        for peg in self.task.assembly.pegs:
            pose = self._jitter(graph.object_poses[(peg, graph.owned(peg, LocationKind.INPUT))])
            self._add(create_peg(self.physics, peg, pose))

    def _filter_connections(self) -> None:
        for c in self.task.assembly.connections:
            for a, b in ((c.male_beam, c.female_beam), (c.peg, c.male_beam), (c.peg, c.female_beam)):
                self.physics.set_collision(a, b, False)
        for a, b in touching_beams(self.task):
            self.physics.set_collision(a, b, False)

    def _warn_overlaps(self) -> None:
        """Log things presented inside one another (the layout puts them there)."""
        self.physics.detect_collisions()
        things = [b for b in self.bodies.values() if b.kind in ("beam", "peg")]
        for i, a in enumerate(things):
            for b in things[i + 1:]:
                points = self.physics.closest(a.name, b.name, 0.0)
                depth = min((p.distance for p in points), default=0.0)
                if depth < -0.001:
                    log.warning("%s: %s and %s start %.1f mm inside one another (check the layout)",
                                self.task.name, a.name, b.name, -depth * 1000)

    # -- bodies ---------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.bodies)

    def body(self, name: str) -> Body:
        try:
            return self.bodies[name]
        except KeyError:
            raise SimulationError(f"no body named {name} in the world of {self.task.name}") from None

    def pose(self, name: str) -> Pose:
        """World pose of a thing's own frame (beam frame at table level, peg bottom)."""
        return self.physics.pose(name) @ self.body(name).frame_in_com

    def poses(self) -> dict[str, Pose]:
        """Poses of every beam and peg."""
        return {n: self.pose(n) for n, b in self.bodies.items() if b.kind in ("beam", "peg")}

    def velocity(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Linear (m/s) and angular (rad/s) velocity of a body's base."""
        self.body(name)
        return self.physics.velocity(name)

    def set_pose(self, name: str, pose: Pose) -> None:
        """Teleport a free beam or peg (scenario set-up); constrained things cannot be moved."""
        body = self.body(name)
        if body.kind not in ("beam", "peg"):
            raise SimulationError(f"{name} is not a beam or a peg")
        if self.held() == name or name in self._seats or self._pinned_with(name):
            raise SimulationError(f"{name} is held, seated or pinned: unseat or release it before moving it")
        self.physics.set_pose(name, pose @ body.frame_in_com.inverse())

    # -- robot ----------------------------------------------------------------
    def finger_distance(self, name: str) -> float:
        """Larger of the two fingers' distances to a body (0 when both touch it), metres."""
        self.body(name)
        return self.gripper.finger_distance(name)

    def grasp(self, name: str, tolerance: float = GRASP_TOLERANCE) -> bool:
        """Attach a beam or peg to the hand if both fingers touch it (within ``tolerance``)."""
        body = self.body(name)
        if body.kind not in ("beam", "peg") or self._is_fixed(name):
            return False
        return self.gripper.grasp(name, tolerance)

    # -- assembly constraints -------------------------------------------------
    def _is_fixed(self, name: str) -> bool:
        return name == self.task.assembly.base

    def seat(self, beam: str, at: Pose | None = None) -> None:
        """Hold ``beam`` with its joints engaged (up to ``SEAT_HOLD``); idempotent.

        With ``at`` (its nominal pose, which the caller found it close to) the engaged
        joints draw it there, as their chamfers do; otherwise it is held where it is.
        """
        body = self.body(beam)
        if body.kind != "beam":
            raise SimulationError(f"only beams are seated, not {beam}")
        if beam in self._seats or self._is_fixed(beam):
            return
        anchor = self.physics.pose(beam) if at is None else at @ body.frame_in_com.inverse()
        (x, y, z), (qx, qy, qz, qw) = anchor.to_pybullet()
        cid = self.physics.hold(beam, (x, y, z), (qx, qy, qz, qw), SEAT_HOLD)
        self._seats[beam] = Seat(body.uid, cid, (x, y, z), (qx, qy, qz, qw))

    def unseat(self, beam: str) -> None:
        seat = self._seats.pop(beam, None)
        if seat is not None:
            self.physics.unfix(seat.constraint)

    def step(self) -> None:
        """Advance one control period; seats whose beams were moved slip (``SLIP``)."""
        super().step()
        base = self.physics.bullet.getBasePositionAndOrientation
        for seat in self._seats.values():  # raw tuples: this runs every period for every seat
            position, orientation = base(seat.uid)
            (x, y, z), (a, b, c) = position, seat.position
            turn = abs(sum(p * q for p, q in zip(orientation, seat.orientation, strict=True)))
            if (x - a) ** 2 + (y - b) ** 2 + (z - c) ** 2 > SLIP**2 or turn < _SLIP_COS:
                self.physics.move_hold(seat.constraint, position, orientation, SEAT_HOLD)
                seat.position, seat.orientation = position, orientation

    def knock(self, beam: str, offset: np.ndarray) -> float:
        """Drive ``beam`` by ``offset`` (m, world) over ``KNOCK_TIME``, as a blow would, with a
        constraint of at most ``KNOCK_FORCE`` (its seat slips, what stands in its way resists),
        stepping the world, then let it come to rest; how far it moved (m)."""
        body = self.body(beam)
        if body.kind != "beam" or self._is_fixed(beam):
            raise SimulationError(f"{beam} is not a beam that can be knocked")
        start = self.physics.pose(beam)
        self.physics.wake(beam)
        position, orientation = start.to_pybullet()
        cid = self.physics.hold(beam, position, orientation, KNOCK_FORCE)
        periods = max(1, round(KNOCK_TIME / self.dt))
        try:
            for period in range(1, periods + 1):
                self.physics.move_hold(cid, start.position + np.asarray(offset, dtype=float) * period / periods,
                                       orientation, KNOCK_FORCE)
                self.step()
        finally:
            self.physics.unfix(cid)
        for _ in range(round(0.2 / self.dt)):
            self.step()
        return float(np.linalg.norm(self.physics.position(beam) - start.position))

    @property
    def seated(self) -> frozenset[str]:
        """Beams held by their joints, the base included."""
        return frozenset(self._seats) | {self.task.assembly.base}

    def connection_of(self, peg: str) -> Connection:
        """The connection ``peg`` fastens (``Assembly.connection_of_peg``; a ``SimulationError`` when none)."""
        try:
            return self.task.assembly.connection_of_peg(peg)
        except KeyError:
            raise SimulationError(f"{peg} is the peg of no connection of {self.task.name}") from None

    def pin(self, peg: str) -> None:
        """Pin the peg and the two beams of its connection rigidly at their current poses."""
        if peg in self._pins:
            return
        if self.held() == peg:
            raise SimulationError(f"release {peg} before pinning it")
        c = self.connection_of(peg)
        self._pins[peg] = (self.physics.fix(peg, c.female_beam, PIN_FORCE),
                           self.physics.fix(c.male_beam, c.female_beam, PIN_FORCE))

    def unpin(self, peg: str) -> None:
        """Undo ``pin`` (the peg and the beams keep their seats, if any)."""
        for cid in self._pins.pop(peg, ()):
            self.physics.unfix(cid)

    @property
    def pinned(self) -> frozenset[str]:
        """Pegs pinned in their holes."""
        return frozenset(self._pins)

    def _pinned_with(self, name: str) -> bool:
        return not self._is_fixed(name) and self.is_pinned(name)

    def is_pinned(self, name: str) -> bool:
        """Whether a peg is pinned, or a beam is pinned by one of its pegs."""
        return any(name == p or name in self.connection_of(p).beams for p in self._pins)

    def pinned_beams(self, beam: str) -> tuple[str, ...]:
        """Pegs that pin ``beam``."""
        return tuple(sorted(p for p in self._pins if beam in self.connection_of(p).beams))

    def seated_beams(self) -> tuple[str, ...]:
        """Beams held in the assembly (seated, or the base), sorted."""
        return tuple(sorted(self.seated))

    # -- sensing --------------------------------------------------------------
    def _contacts(self, a: str, b: str | None) -> list[Contact]:
        self.body(a)
        if b is not None:
            self.body(b)
        return self.physics.contacts(a, b)

    def contact_force(self, a: str, b: str | None = None, exclude: tuple[str, ...] = ()) -> float:
        """Sum of the normal contact forces (N) on ``a`` from ``b`` (default: from anything)."""
        skip = {self.body(n).uid for n in exclude}
        return float(sum(p.normal_force for p in self._contacts(a, b) if p.body_b not in skip))

    def contact_force_vector(self, a: str, exclude: tuple[str, ...] = ()) -> np.ndarray:
        """Net normal contact force (N, world frame) that everything but ``exclude`` exerts on ``a``."""
        skip = {self.body(n).uid for n in exclude}
        total = np.zeros(3)
        for p in self._contacts(a, None):
            if p.body_b not in skip:
                total += p.normal_force * np.asarray(p.normal_on_b)
        return total

    def hole_axes(self, peg: str) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """For both joints of the peg's connection: hole point, axis and top-surface height (m)."""
        c = self.connection_of(peg)
        axes = []
        for beam, joint in ((c.male_beam, c.male_joint), (c.female_beam, c.female_joint)):
            frame = self.pose(beam)
            hole = (frame @ Pose.translation_only(self.task.assembly.joint(joint).position_mm / 1000, 0, 0)).position
            axes.append((hole, frame.axis(2), float(frame.position[2] + AXIS_HEIGHT + PROFILE / 2)))
        return axes

    def peg_state(self, peg: str) -> PegState:
        """Depth and lateral error of a peg against the holes of its connection (geometric)."""
        pose = self.pose(peg)
        bottom, direction = pose.position, pose.axis(2)
        depth, lateral = -math.inf, 0.0
        for hole, axis, surface in self.hole_axes(peg):
            along = (surface - bottom[2]) / direction[2] if abs(direction[2]) > 1e-6 else 0.0
            at_surface = bottom + along * direction
            offset = at_surface - hole
            offset = offset - (offset @ axis) * axis
            lateral = max(lateral, float(np.linalg.norm(offset)))
            depth = max(depth, surface - float(bottom[2]))
        return PegState(depth, lateral)

    def hole_reaction(self, peg: str) -> float:
        """Upward force (N) of the virtual surface on a peg pressed beside its hole."""
        state = self.peg_state(peg)
        return SURFACE_STIFFNESS * state.depth if state.blocked else 0.0
