"""``Physics``: the one facade on a pybullet client, shared by assembly runs and lift tests.

A ``Physics`` owns one ``pybullet_utils.bullet_client.BulletClient`` (DIRECT, or GUI),
so nothing in the project passes client ids around or touches the global ``pybullet``
module's client state: two facades in one process are two separate worlds. It sets
gravity, the time step, the solver iterations, deterministic overlapping pairs and
``pybullet_data``'s search path, and keeps the bodies by name (name → uid and back).

Frames and units: world frame, z up, metres, seconds, newtons. A body's *base frame*
is the frame pybullet reports and resets for the base: its centre-of-mass (inertial)
frame, which is the link frame only when the inertial origin is the identity. Worlds
that address another frame of a body (a beam's own frame, an object's mesh frame)
keep the fixed transform between the two themselves. Quaternions are ``(x, y, z, w)``.

The common queries (poses, velocities, link poses, joint states, contacts, closest
points) and the constraints every cell makes (a body fixed to another where it is, a
body held at a world pose, coupled joints) are methods here; anything more specialised
(shapes, motors, the camera) goes through :attr:`Physics.bullet`, the client itself,
which binds the client id to every pybullet function.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pybullet_data
from pybullet_utils.bullet_client import BulletClient

from joinery.errors import SimulationError
from joinery.se3 import Pose

from .bullet import pybullet
from .settings import SimSettings

log = logging.getLogger(__name__)

GRAVITY = (0.0, 0.0, -9.81)
"""Gravity (m/s², world frame) unless told otherwise."""


class Contact(NamedTuple):
    """One contact or closest point, as pybullet gives it (world frame, metres, newtons).

    ``body_a``/``body_b`` are uids (``Physics.name`` names them), links -1 for the base;
    ``normal_on_b`` points from B towards A; ``distance`` is negative when the bodies
    interpenetrate; ``normal_force`` is 0 for closest points.
    """

    flag: int
    body_a: int
    body_b: int
    link_a: int
    link_b: int
    position_on_a: tuple[float, float, float]
    position_on_b: tuple[float, float, float]
    normal_on_b: tuple[float, float, float]
    distance: float
    normal_force: float
    lateral_friction_1: float
    lateral_friction_direction_1: tuple[float, float, float]
    lateral_friction_2: float
    lateral_friction_direction_2: tuple[float, float, float]


@dataclass(frozen=True)
class BodyState:
    """Where a body is: its base frame (position, ``(x, y, z, w)`` quaternion) and the positions
    of its joints in index order (empty for a body without joints)."""

    name: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    joints: tuple[float, ...]


class _Client(BulletClient):
    """A ``BulletClient`` connected without an options string: the stock constructor always
    passes ``options=''``, for which pybullet prints ``argv[0]=`` on the C-level stdout
    (where it would break a command's JSON output)."""

    def __init__(self, connection_mode: int):
        self._shapes: dict = {}
        self._pid = os.getpid()
        self._client = pybullet.connect(connection_mode)


class Physics:
    """One pybullet world: the client, its settings and its bodies by name.

    ``gui`` opens the pybullet GUI (needs a display); ``time_step`` is the simulated
    seconds per :meth:`step`. Raises :class:`SimulationError` when pybullet cannot
    connect. Use it as a context manager, or call :meth:`close`.
    """

    def __init__(self, gui: bool = False, time_step: float = 1.0 / 240.0, solver_iterations: int = 50,
                 gravity: Sequence[float] = GRAVITY, deterministic: bool = True):
        mode = pybullet.GUI if gui else pybullet.DIRECT
        try:
            bullet = _Client(mode)
        except pybullet.error as error:
            raise SimulationError(f"cannot connect to pybullet in {'GUI' if gui else 'DIRECT'} mode ({error})") \
                from error
        if not bullet.getConnectionInfo()["isConnected"]:
            raise SimulationError(f"cannot connect to pybullet in {'GUI' if gui else 'DIRECT'} mode"
                                  + (" (a GUI needs a display)" if gui else ""))
        self.bullet: BulletClient = bullet
        """The client: every pybullet function, bound to this world."""
        self.time_step = float(time_step)
        self._names: dict[str, int] = {}
        self._uids: dict[int, str] = {}
        self._open = True
        bullet.resetSimulation()
        bullet.setAdditionalSearchPath(pybullet_data.getDataPath())
        bullet.setGravity(*(float(g) for g in gravity))
        bullet.setTimeStep(self.time_step)
        bullet.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations),
                                         deterministicOverlappingPairs=int(deterministic))
        # bound once: BulletClient builds a new partial on every attribute access
        self._step = bullet.stepSimulation
        self._base = bullet.getBasePositionAndOrientation
        self._reset_base = bullet.resetBasePositionAndOrientation
        self._base_velocity = bullet.getBaseVelocity
        self._reset_velocity = bullet.resetBaseVelocity
        self._link_state = bullet.getLinkState
        self._joint_states = bullet.getJointStates
        self._contact_points = bullet.getContactPoints
        self._closest_points = bullet.getClosestPoints

    # -- bodies by name -------------------------------------------------------
    def add(self, name: str, uid: int) -> int:
        """Name a body that is already in this client; returns its uid."""
        if uid < 0:
            raise SimulationError(f"pybullet could not create the body {name}")
        if name in self._names:
            raise SimulationError(f"a body named {name} is already in this world")
        self._names[name] = uid
        self._uids[uid] = name
        return uid

    def load_urdf(self, name: str, path: str, pose: Pose = Pose(), fixed: bool = False, **options: object) -> int:
        """Load a URDF (a path, or one inside ``pybullet_data``) as ``name`` with its base frame at ``pose``."""
        position, orientation = pose.to_pybullet()
        try:
            uid = self.bullet.loadURDF(str(path), position, orientation, useFixedBase=fixed, **options)
        except pybullet.error as error:
            raise SimulationError(f"pybullet cannot load {path} as {name} ({error})") from error
        return self.add(name, uid)

    def create_body(self, name: str, mass: float, collision: int, visual: int = -1, pose: Pose = Pose(),
                    **options: object) -> int:
        """A multibody of the given shapes (mass 0: static) as ``name``, its base frame at ``pose``."""
        position, orientation = pose.to_pybullet()
        uid = self.bullet.createMultiBody(float(mass), collision, visual, position, orientation, **options)
        return self.add(name, uid)

    def uid(self, name: str) -> int:
        """The uid of the body ``name``; :class:`SimulationError` naming it when there is none."""
        try:
            return self._names[name]
        except KeyError:
            raise SimulationError(f"no body named {name} in this world (bodies: {', '.join(self._names)})") from None

    def name(self, uid: int) -> str | None:
        """The name of body ``uid``, None for a body that was never named."""
        return self._uids.get(uid)

    @property
    def names(self) -> tuple[str, ...]:
        """Named bodies in the order they were added."""
        return tuple(self._names)

    def __contains__(self, name: object) -> bool:
        return name in self._names

    # -- state ----------------------------------------------------------------
    def pose(self, name: str) -> Pose:
        """World pose of the body's base frame (its centre-of-mass frame, see the module docstring)."""
        position, orientation = self._base(self.uid(name))
        return Pose.from_quaternion(position, orientation)

    def position(self, name: str) -> np.ndarray:
        """World position (3,) of the body's base frame, metres."""
        return np.asarray(self._base(self.uid(name))[0])

    def set_pose(self, name: str, pose: Pose, at_rest: bool = True) -> None:
        """Teleport the body's base frame to ``pose`` and wake it; ``at_rest`` also zeroes its velocity."""
        uid = self.uid(name)
        position, orientation = pose.to_pybullet()
        self._reset_base(uid, position, orientation)
        if at_rest:
            self._reset_velocity(uid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        self.wake(name)

    def wake(self, name: str) -> None:
        """Wake a sleeping body (``allow_sleep``): a constraint moved under it does not."""
        self.bullet.changeDynamics(self.uid(name), -1, activationState=self.bullet.ACTIVATION_STATE_WAKE_UP)

    def allow_sleep(self, name: str) -> None:
        """Let the body fall asleep once it has rested a while: a sleeping body is not
        integrated, so it cannot creep under contact-solver noise (a standing peg drifts
        about 0.1 mm a minute awake). Contacts with moving bodies, constraints and
        :meth:`set_pose` wake it."""
        self.bullet.changeDynamics(self.uid(name), -1, activationState=self.bullet.ACTIVATION_STATE_ENABLE_SLEEPING)

    def velocity(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Linear (m/s) and angular (rad/s) velocity of the body's base, world frame."""
        v, w = self._base_velocity(self.uid(name))
        return np.asarray(v), np.asarray(w)

    def link_pose(self, name: str, link: int) -> Pose:
        """World pose of link ``link``'s URDF frame (forward kinematics computed now)."""
        state = self._link_state(self.uid(name), link, computeForwardKinematics=True)
        return Pose.from_quaternion(state[4], state[5])

    def link_centre(self, name: str, link: int) -> np.ndarray:
        """World position (3,) of link ``link``'s centre of mass (forward kinematics computed now)."""
        return np.asarray(self._link_state(self.uid(name), link, computeForwardKinematics=True)[0])

    def joint_positions(self, name: str, joints: Sequence[int]) -> np.ndarray:
        """Positions (rad or m) of the body's ``joints``."""
        return np.array([s[0] for s in self._joint_states(self.uid(name), joints)])

    def joint_velocities(self, name: str, joints: Sequence[int]) -> np.ndarray:
        """Velocities (rad/s or m/s) of the body's ``joints``."""
        return np.array([s[1] for s in self._joint_states(self.uid(name), joints)])

    def reset_joints(self, name: str, joints: Sequence[int], values: Sequence[float] | np.ndarray) -> None:
        """Set the body's ``joints`` to ``values`` at rest (kinematically, no dynamics)."""
        uid, reset = self.uid(name), self.bullet.resetJointState
        for joint, value in zip(joints, values, strict=True):
            reset(uid, joint, float(value), 0.0)

    def snapshot(self) -> tuple[BodyState, ...]:
        """Where every named body is now (what a picture of the world depends on)."""
        states = []
        for name, uid in self._names.items():
            position, orientation = self._base(uid)
            count = self.bullet.getNumJoints(uid)
            joints = tuple(s[0] for s in self._joint_states(uid, range(count))) if count else ()
            states.append(BodyState(name, tuple(position), tuple(orientation), joints))
        return tuple(states)

    def show(self, states: Sequence[BodyState]) -> None:
        """Put the named bodies where ``states`` has them, kinematically (no velocities, no
        stepping; constraints are left as they are): a copy of a world posed for a picture."""
        reset_joint = self.bullet.resetJointState
        for state in states:
            uid = self._names.get(state.name)
            if uid is None:
                continue
            self._reset_base(uid, state.position, state.orientation)
            for joint, value in enumerate(state.joints):
                reset_joint(uid, joint, value)

    # -- contacts -------------------------------------------------------------
    def contacts(self, a: str, b: str | None = None, link_a: int | None = None) -> list[Contact]:
        """Contact points of the last step between ``a`` (its link ``link_a``, default any) and
        ``b`` (default: anything)."""
        options: dict[str, int] = {"bodyA": self.uid(a)}
        if b is not None:
            options["bodyB"] = self.uid(b)
        if link_a is not None:
            options["linkIndexA"] = link_a
        return [Contact._make(p) for p in self._contact_points(**options)]

    def closest(self, a: str, b: str, distance: float, link_a: int | None = None,
                link_b: int | None = None) -> list[Contact]:
        """Closest points between ``a`` and ``b`` (their links ``link_a``/``link_b``, default
        every link) that are nearer than ``distance`` (m), computed now."""
        options = {}
        if link_a is not None:
            options["linkIndexA"] = link_a
        if link_b is not None:
            options["linkIndexB"] = link_b
        return [Contact._make(p) for p in self._closest_points(self.uid(a), self.uid(b), distance, **options)]

    def detect_collisions(self) -> None:
        """Update the contact points without stepping (after teleporting bodies)."""
        self.bullet.performCollisionDetection()

    def set_collision(self, a: str, b: str, enabled: bool, link_a: int = -1, link_b: int = -1) -> None:
        """Enable or disable collisions between link ``link_a`` of ``a`` and ``link_b`` of ``b``."""
        self.bullet.setCollisionFilterPair(self.uid(a), self.uid(b), link_a, link_b, int(enabled))

    # -- constraints ----------------------------------------------------------
    def fix(self, child: str, parent: str, max_force: float, parent_link: int = -1,
            at: tuple[Sequence[float], Sequence[float]] | None = None) -> int:
        """Fix ``child``'s base frame to ``parent`` (its link ``parent_link``: the URDF link frame) with at
        most ``max_force``: where it is now, or at ``at`` (position, quaternion in the parent's frame)."""
        bullet, parent_uid, child_uid = self.bullet, self.uid(parent), self.uid(child)
        if at is None:
            frame = (bullet.getLinkState(parent_uid, parent_link, computeForwardKinematics=True)[4:6]
                     if parent_link >= 0 else self._base(parent_uid))
            inverse = bullet.invertTransform(frame[0], frame[1])
            at = bullet.multiplyTransforms(inverse[0], inverse[1], *self._base(child_uid))
        constraint = bullet.createConstraint(parent_uid, parent_link, child_uid, -1, bullet.JOINT_FIXED, [0, 0, 0],
                                             list(at[0]), [0, 0, 0], parentFrameOrientation=list(at[1]))
        bullet.changeConstraint(constraint, maxForce=max_force)
        return constraint

    def hold(self, name: str, position: Sequence[float], orientation: Sequence[float], max_force: float,
             frame: tuple[Sequence[float], Sequence[float]] = ((0, 0, 0), (0, 0, 0, 1))) -> int:
        """Hold ``name`` at a world pose with at most ``max_force``: its ``frame`` (position, quaternion in
        its base frame; the base frame itself by default) at ``position`` and ``orientation``."""
        bullet = self.bullet
        constraint = bullet.createConstraint(self.uid(name), -1, -1, -1, bullet.JOINT_FIXED, [0, 0, 0],
                                             list(frame[0]), list(position), list(frame[1]), list(orientation))
        bullet.changeConstraint(constraint, maxForce=max_force)
        return constraint

    def move_hold(self, constraint: int, position: Sequence[float], orientation: Sequence[float],
                  max_force: float) -> None:
        """Move the world pose a ``hold`` constraint holds its body at."""
        self.bullet.changeConstraint(constraint, jointChildPivot=list(position),
                                     jointChildFrameOrientation=list(orientation), maxForce=max_force)

    def couple(self, name: str, link_a: int, link_b: int, ratio: float, erp: float, max_force: float) -> int:
        """Couple joints ``link_a`` and ``link_b`` of ``name`` by a gear (pybullet's ``gearRatio`` is
        ``-ratio``: ratio 1 drives both alike, as a Panda's fingers)."""
        bullet, uid = self.bullet, self.uid(name)
        constraint = bullet.createConstraint(uid, link_a, uid, link_b, bullet.JOINT_GEAR, [1, 0, 0], [0, 0, 0],
                                             [0, 0, 0])
        bullet.changeConstraint(constraint, gearRatio=-ratio, erp=erp, maxForce=max_force)
        return constraint

    def unfix(self, constraint: int) -> None:
        """Remove a constraint made by ``fix``, ``hold`` or ``couple``."""
        self.bullet.removeConstraint(constraint)

    # -- time and lifetime ----------------------------------------------------
    def overview(self, settings: SimSettings, width: int = 320, height: int = 240) -> np.ndarray:
        """RGB picture (height x width x 3, uint8) from the settings' camera, orbiting
        ``camera_target`` (m) at ``camera_distance`` (m), ``camera_yaw`` and ``camera_pitch``
        (degrees), 50 degrees field of view (tiny renderer)."""
        bullet, s = self.bullet, settings
        view = bullet.computeViewMatrixFromYawPitchRoll(list(s.camera_target), s.camera_distance, s.camera_yaw,
                                                        s.camera_pitch, 0.0, 2)
        projection = bullet.computeProjectionMatrixFOV(50.0, width / height, 0.05, 5.0)
        image = bullet.getCameraImage(width, height, view, projection, renderer=bullet.ER_TINY_RENDERER,
                                      flags=bullet.ER_NO_SEGMENTATION_MASK)
        rgba = np.reshape(np.asarray(image[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3].copy()

    def step(self, count: int = 1) -> None:
        """Advance ``count`` physics steps of ``time_step`` seconds."""
        step = self._step
        for _ in range(count):
            step()

    @property
    def connected(self) -> bool:
        return self._open

    def close(self) -> None:
        """Disconnect the client; idempotent."""
        if self._open:
            self._open = False
            try:
                self.bullet.disconnect()
            except pybullet.error:
                pass

    def __enter__(self) -> Physics:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
