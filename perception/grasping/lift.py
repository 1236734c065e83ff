"""The lift test of a grasp in pybullet (thesis 5.1: approach, close, lift 10 cm, hold 10 s).

``lift_test`` builds a fresh world per call (a :class:`LiftWorld` on a headless
:class:`~joinery.skills.sim.physics.Physics` of its own): the table is the plane z = 0,
the object a dynamic body made from its true mesh (:mod:`.bodies`) at the given pose,
and the hand a free body whose base link is
driven by a fixed constraint to the world (moved with ``changeConstraint``), so it neither
falls nor yields much to contact. Time step 1/240 s with 50 solver iterations: at 1/120 s,
or with 20 iterations, wrapping three-finger grasps that hold at 1/240 s and 50 slip, and
the Panda's gear-coupled fingers drift apart. The protocol, in the world frame (metres, s):

1. the hand, opened to the grasp's ``opening`` amplitude, is checked for penetrating the
   table or the object at the grasp pose and at the pre-grasp pose (the grasp pose moved back
   ``approach`` along the hand's approach axis); deep penetration ends the test with a reason naming it;
2. the object settles on the table with the hand at the pre-grasp pose;
3. linear approach to the grasp pose;
4. every joint is driven along the grasp's eigengrasp towards amplitude 1 (or
   ``amplitude + squeeze``) by position motors, at most at the URDF's joint speeds, whose
   force limits make the grip about the hand's ``grip_force``: the touch links' pressing
   forces are balanced over their closing directions (:meth:`LiftWorld.touch_forces`; both
   Panda fingers at 70 N), a prismatic joint gets the force of the touch links it moves, a
   revolute joint that force at their lever, at most the URDF effort; URDF ``mimic`` joints
   are coupled by gear constraints (the Panda's fingers); the contacts of every touch link
   on the object are recorded, in the object frame, once the hand has closed;
5. the hand rises ``lift`` along world z, then holds still for ``hold``.

The grasp is stable iff the object's centre of mass rose at least ``success_fraction`` of
the lift by the end of the hold and at least two touch links still touch it. The same
inputs and seed give the same result (``deterministicOverlappingPairs`` and a world
rebuilt per call); the seed only matters when ``jitter`` moves the object.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from joinery.errors import PerceptionError, SimulationError
from joinery.se3 import Pose
from joinery.skills.sim.physics import Physics

from ..objects import ObjectInstance
from .bodies import HandBody, ObjectBody, create_object, load_hand
from .grasp import Grasp
from .hand_spec import HandSpec

log = logging.getLogger(__name__)

TABLE, OBJECT, HAND = "table", "object", "hand"
"""Names of the bodies of a :class:`LiftWorld`."""
TABLE_FRICTION = 0.6
MIN_SHARE = 0.1
"""Every closing touch link presses with at least this fraction of the grip force."""
CONTACT_DISTANCE = 0.0005
"""A contact point this close (m) counts as touching."""


@dataclass(frozen=True)
class LiftSettings:
    """The protocol (metres, seconds) and how it is simulated.

    ``squeeze`` None commands amplitude 1 (fully closed) and lets the force limits set
    the grip, like a real gripper; a number commands ``amplitude + squeeze`` instead.
    """

    approach: float = 0.10
    lift: float = 0.10
    hold: float = 10.0
    time_step: float = 1.0 / 240.0
    solver_iterations: int = 50
    settle: float = 0.25
    approach_time: float = 0.4
    closing_time: float = 1.0
    lift_time: float = 1.0
    squeeze: float | None = None
    success_fraction: float = 0.8
    penetration: float = 0.003
    """Deeper hand penetration (m) of the table or object at the (pre-)grasp pose ends the test."""
    hand_force: float = 2000.0
    """Force limit (N) of the constraint that carries the hand."""
    drop_time: float = 0.25
    """The test ends early once the object has touched no hand link for this long (s)."""
    jitter: float = 0.0
    """Uniform lateral noise (m) on the object's position, drawn from the seed."""


@dataclass(frozen=True)
class LiftResult:
    """``stable``; ``lifted``: the rise of the object's centre of mass (m) when the test
    ended; ``contacts``: touch link -> (n, 3) contact points on the object in the object
    frame, recorded when the hand had closed; ``reason``: "held", "slipped during hold",
    "dropped while lifting", "no contact", "hand hits the table at the grasp pose", ...;
    simulated and wall-clock seconds."""

    stable: bool
    lifted: float
    contacts: dict[str, np.ndarray]
    reason: str
    sim_seconds: float
    wall_seconds: float


class LiftWorld:
    """A lift test's world on its own :class:`Physics`: the bodies ``table``, ``object`` and
    ``hand``. Poses are world poses (metres) of the object frame and of the hand's base link."""

    def __init__(self, instance: ObjectInstance, object_pose: Pose, hand: HandSpec, hand_pose: Pose,
                 settings: LiftSettings = LiftSettings()):
        self.settings, self.spec = settings, hand
        self.steps = 0
        try:
            self.physics = Physics(time_step=settings.time_step, solver_iterations=settings.solver_iterations)
        except SimulationError as error:
            raise PerceptionError(f"cannot start a pybullet client for the lift test ({error})") from error
        try:
            bullet = self.physics.bullet
            plane = bullet.createCollisionShape(bullet.GEOM_PLANE)
            table = self.physics.create_body(TABLE, 0.0, plane)
            bullet.changeDynamics(table, -1, lateralFriction=TABLE_FRICTION)
            self.object: ObjectBody = create_object(self.physics, OBJECT, instance, object_pose)
            self.hand: HandBody = load_hand(self.physics, HAND, hand, hand_pose)
            self._setup_hand(hand_pose)
        except Exception:
            self.close()
            raise

    def _setup_hand(self, pose: Pose) -> None:
        h, spec, bullet = self.hand, self.spec, self.physics.bullet
        self.open = np.clip(spec.open, h.limits[:, 0], h.limits[:, 1])
        self.set_hand(pose)
        at = pose.to_pybullet()
        self._constraint = self.physics.hold(HAND, at[0], at[1], self.settings.hand_force,
                                             frame=h.frame_in_com.to_pybullet())
        for child, parent, multiplier in h.mimics:
            self.physics.couple(HAND, parent, child, ratio=multiplier, erp=0.2, max_force=4 * spec.grip_force)
        self._motor = bullet.setJointMotorControl2
        self._position_control = bullet.POSITION_CONTROL
        self.grip_forces = [self.joint_forces(e) for e in range(len(spec.eigengrasps))]
        """Motor force limits per eigengrasp, worked out at the open hand before anything moves."""
        self.forces = self.grip_forces[0]
        self.command(self.open)

    def _touch_positions(self, q: np.ndarray) -> np.ndarray:
        """Centres of mass (T, 3) of the touch links in the base link frame at joints ``q``."""
        h = self.hand
        self.physics.reset_joints(HAND, h.joints, np.clip(q, h.limits[:, 0], h.limits[:, 1]))
        points = np.array([self.physics.link_centre(HAND, h.links[t]) for t in self.spec.touch_links])
        return self.pose(HAND).inverse().transform(points)

    def touch_forces(self, eigengrasp: int) -> np.ndarray:
        """The force (N) each touch link may press with so that the squeezes balance: weights
        w >= 0 with sum 1 that cancel the links' closing directions (NNLS), the strongest link
        pressing with the hand's ``grip_force`` (the Panda: both fingers at 70 N; a thumb
        opposing two fingers: the thumb at the grip force, each finger at half of it)."""
        spec = self.spec
        start = self._touch_positions(spec.joint_positions(eigengrasp, 0.0))
        end = self._touch_positions(spec.joint_positions(eigengrasp, 1.0))
        self._touch_positions(self.open)
        moves = end - start
        lengths = np.linalg.norm(moves, axis=1)
        moving = lengths > 1e-6
        forces = np.zeros(len(spec.touch_links))
        if not moving.any():
            return forces
        directions = moves[moving] / lengths[moving, None]
        count = len(directions)
        # min |sum w d|^2 + 0.01 |w|^2 with sum w = 1 (weighted row), w >= 0: the most even balance
        system = np.vstack([directions.T, 0.1 * np.eye(count), 10.0 * np.ones(count)])
        weights, _ = nnls(system, np.concatenate([np.zeros(3 + count), [10.0]]))
        if weights.max() <= 0:
            weights = np.ones(count)
        weights = np.maximum(weights / weights.max(), MIN_SHARE)
        forces[moving] = spec.grip_force * weights
        return forces

    def joint_forces(self, eigengrasp: int) -> np.ndarray:
        """Motor force limits for closing along ``eigengrasp``: a prismatic joint gets the
        force of the touch links it moves; a revolute joint that force at their lever
        (distance from its axis), at most its URDF effort; a joint moving no touch link its effort."""
        h, spec, physics, bullet = self.hand, self.spec, self.physics, self.physics.bullet
        pressing = dict(zip(spec.touch_links, self.touch_forces(eigengrasp), strict=True))
        parents = {j: bullet.getJointInfo(h.uid, j)[16] for j in range(max(h.links.values()) + 1)}
        forces = []
        for j in h.joints:
            info = bullet.getJointInfo(h.uid, j)
            effort = info[10] if info[10] > 0 else np.inf
            frame = physics.link_pose(HAND, j)
            axis, origin = frame.rotation_matrix @ np.asarray(info[13]), frame.position
            limit = 0.0
            for name, force in pressing.items():
                link = h.links[name]
                while link not in (-1, j):
                    link = parents[link]
                if link != j:
                    continue
                if info[2] == bullet.JOINT_PRISMATIC:
                    limit = max(limit, force)
                else:
                    point = physics.link_centre(HAND, h.links[name]) - origin
                    limit = max(limit, force * float(np.linalg.norm(point - (point @ axis) * axis)))
            forces.append(min(effort, limit) if limit > 0 else effort)
        return np.array(forces)

    def close(self) -> None:
        """Close the world's ``Physics``; idempotent."""
        physics = getattr(self, "physics", None)
        if physics is not None:
            physics.close()

    def __enter__(self) -> LiftWorld:
        return self

    def __exit__(self, *_) -> None:
        self.close()

    # -- time and state -------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        return self.steps * self.settings.time_step

    def step(self, count: int = 1) -> None:
        self.physics.step(count)
        self.steps += count

    def pose(self, name: str) -> Pose:
        """World pose of the object frame (``object``) or of the hand's base link (``hand``)."""
        frame = {OBJECT: self.object.frame_in_com, HAND: self.hand.frame_in_com}
        if name not in frame:
            raise PerceptionError(f"no movable body named {name!r} in the lift world; known: object, hand")
        return self.physics.pose(name) @ frame[name]

    def centre_of_mass(self) -> np.ndarray:
        """World position (3,) of the object's centre of mass."""
        return self.physics.position(OBJECT)

    # -- the hand -------------------------------------------------------------------
    def set_hand(self, pose: Pose, q: np.ndarray | None = None) -> None:
        """Teleport the hand at rest to ``pose`` (its base link's world pose), its joints at ``q``
        (default: open)."""
        self.physics.set_pose(HAND, pose @ self.hand.frame_in_com.inverse())
        q = self.open if q is None else np.clip(q, self.hand.limits[:, 0], self.hand.limits[:, 1])
        self.physics.reset_joints(HAND, self.hand.joints, q)

    def drive_hand(self, pose: Pose) -> None:
        """Move the target of the hand's constraint to ``pose`` (its base link's world pose)."""
        position, orientation = pose.to_pybullet()
        self.physics.move_hold(self._constraint, position, orientation, self.settings.hand_force)

    def grip(self, eigengrasp: int, q: np.ndarray) -> None:
        """Close towards joints ``q`` with the force limits of ``eigengrasp``."""
        self.forces = self.grip_forces[eigengrasp]
        self.command(q)

    def command(self, q: np.ndarray) -> None:
        """Position targets for the hand's joints (clipped to their limits), at the force limits
        and at most the URDF's joint velocity limits."""
        q = np.clip(q, self.hand.limits[:, 0], self.hand.limits[:, 1])
        for j, target, force, speed in zip(self.hand.joints, q, self.forces, self.hand.speeds, strict=True):
            extra = {"maxVelocity": float(speed)} if speed > 0 else {}
            self._motor(self.hand.uid, j, self._position_control, targetPosition=float(target), force=float(force),
                        **extra)

    def penetration(self, name: str) -> float:
        """How deep (m) the hand reaches into ``table`` or ``object`` (0 when apart)."""
        return max([-p.distance for p in self.physics.closest(HAND, name, 0.0)] + [0.0])

    def touches(self) -> dict[str, np.ndarray]:
        """Contact points (n, 3; world) on the object of every touch link that touches it."""
        found = {}
        for name in self.spec.touch_links:
            points = self.physics.contacts(HAND, OBJECT, link_a=self.hand.links[name])
            close = [p.position_on_b for p in points if p.distance <= CONTACT_DISTANCE]
            if close:
                found[name] = np.array(close)
        return found

    def hand_touches_object(self) -> bool:
        return any(p.distance <= CONTACT_DISTANCE for p in self.physics.contacts(HAND, OBJECT))


def lift_test(instance: ObjectInstance, object_pose: Pose, grasp: Grasp, hand: HandSpec,
              settings: LiftSettings = LiftSettings(), seed: int = 0) -> LiftResult:
    """Run the lift protocol (module docstring) for ``grasp`` on ``instance`` resting at
    ``object_pose`` (world pose of the object frame, on the table z = 0)."""
    started = time.perf_counter()
    if grasp.hand != hand.name:
        raise PerceptionError(f"the grasp is for hand {grasp.hand!r}, the lift test got hand {hand.name!r}")
    if not 0 <= grasp.eigengrasp < len(hand.eigengrasps):
        raise PerceptionError(f"hand {hand.name} has no eigengrasp {grasp.eigengrasp} "
                              f"(it has {len(hand.eigengrasps)})")
    if settings.jitter > 0:
        dx, dy = np.random.default_rng(seed).uniform(-settings.jitter, settings.jitter, 2)
        object_pose = object_pose.shifted(np.array([dx, dy, 0.0]))
    target = grasp.pose
    approach = target.rotation_matrix @ hand.approach
    pre = target.shifted(-settings.approach * approach)
    dt = settings.time_step
    with LiftWorld(instance, object_pose, hand, pre, settings) as world:
        def result(stable: bool, reason: str, contacts: dict[str, np.ndarray] | None = None,
                   lifted: float = 0.0) -> LiftResult:
            wall = time.perf_counter() - started
            log.info("lift test of %s %d with %s: %s (rise %.3f m, %.1f s simulated, %.2f s wall, %.0f steps/s)",
                     instance.object_class, instance.index, hand.name, reason, lifted, world.time, wall,
                     world.steps / max(wall, 1e-9))
            return LiftResult(stable, lifted, contacts or {}, reason, world.time, wall)

        shaped = hand.joint_positions(grasp.eigengrasp, grasp.opening)
        for where, pose in (("grasp", target), ("pre-grasp", pre)):
            world.set_hand(pose, shaped)
            world.physics.detect_collisions()
            if world.penetration(TABLE) > settings.penetration:
                return result(False, f"hand hits the table at the {where} pose")
            if world.penetration(OBJECT) > settings.penetration:
                return result(False, f"hand penetrates the object at the {where} pose")
        world.set_hand(pre, shaped)
        world.command(shaped)

        world.step(round(settings.settle / dt))
        rest = world.centre_of_mass()
        drift = np.linalg.norm(world.pose(OBJECT).position - object_pose.position)
        if drift > 0.01:
            log.warning("%s %d moved %.1f mm while settling: is object_pose resting on the table?",
                        instance.object_class, instance.index, drift * 1000)

        steps = max(1, round(settings.approach_time / dt))
        for n in range(1, steps + 1):
            world.drive_hand(pre.shifted(settings.approach * approach * n / steps))
            world.step()

        closed = hand.joint_positions(grasp.eigengrasp, 1.0 if settings.squeeze is None
                                      else min(1.0, grasp.amplitude + settings.squeeze))
        world.grip(grasp.eigengrasp, closed)
        world.step(round(settings.closing_time / dt))
        touching = world.touches()
        frame = world.pose(OBJECT).inverse()
        contacts = {name: frame.transform(points) for name, points in touching.items()}
        if not touching:
            return result(False, "no contact", contacts, float(world.centre_of_mass()[2] - rest[2]))

        check = max(1, round(0.05 / dt))
        patience = max(1, round(settings.drop_time / dt / check))
        enough = settings.success_fraction * settings.lift
        lifted = 0.0
        for phase, count in (("lift", round(settings.lift_time / dt)), ("hold", round(settings.hold / dt))):
            failure = "dropped while lifting" if phase == "lift" or lifted < enough else "slipped during hold"
            apart = 0
            for n in range(1, count + 1):
                if phase == "lift":
                    world.drive_hand(target.shifted(np.array([0, 0, settings.lift * n / count])))
                world.step()
                if n % check == 0:
                    apart = 0 if world.hand_touches_object() else apart + 1
                    if apart >= patience:
                        return result(False, failure, contacts, float(world.centre_of_mass()[2] - rest[2]))
            lifted = float(world.centre_of_mass()[2] - rest[2])
        held_by = world.touches()
        if lifted >= enough and len(held_by) >= 2:
            return result(True, "held", contacts, lifted)
        return result(False, failure if lifted < enough else "slipped during hold", contacts, lifted)
