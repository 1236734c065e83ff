"""The Franka Panda of ``pybullet_data``: joint targets, coupled fingers, IK and FK.

Joints 0–6 are the arm, 9 and 10 the prismatic fingers (0–0.04 m each, the finger
gap is their sum); link 11 ``panda_grasptarget`` (0.105 m below the hand, between
the finger pads) is the end-effector frame: z out of the hand, the fingers close
along its y. The URDF's mimic tag is ignored by pybullet, so the fingers are
coupled by a ``JOINT_GEAR`` constraint (gear ratio -1) and only finger 9 is driven.

The arm is position-controlled (pybullet's joint PD motors at the URDF's effort
limits, with velocity feed-forward): unlike setting joint states kinematically,
contacts then push back on the hand, so forces on held objects are physical and
the arm cannot tunnel through the table. IK and FK run on a kinematic copy of the
robot in a ``Physics`` of its own, so solving never disturbs the simulated robot.
"""

from __future__ import annotations

import hashlib
import logging
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

from joinery.cache import cache_dir, write_atomic
from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error

from .physics import Physics

log = logging.getLogger(__name__)

URDF = "franka_panda/panda.urdf"
"""pybullet_data's Panda: visual meshes of about 100 k triangles, collision hulls of 3.5 k."""
ARM = tuple(range(7))
FINGERS = (9, 10)
EE_LINK = 11
HAND_LINK = 8
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
"""Joint positions (rad) of the start posture: hand 0.49 m above the table, pointing down."""
SEED_POSTURES = (
    HOME,
    (0.0, 0.3, 0.0, -2.2, 0.0, 2.5, 0.785),
    (0.0, -0.3, 0.0, -2.9, 0.0, 2.6, 0.785),
    (-1.2, 0.3, 0.0, -2.2, 0.0, 2.5, 0.785),
    (1.2, 0.3, 0.0, -2.2, 0.0, 2.5, 0.785),
    (0.0, 1.0, 0.0, -1.0, 0.0, 2.0, 0.785),
)
"""Other starts for IK when the seed does not converge: home, reaching low, near, far, sideways."""
FINGER_OPEN = 0.04
"""Largest opening of one finger (m); the gap is twice this."""
FINGER_FORCE = 40.0
"""Force of the finger motor (N)."""
POSITION_GAIN = 0.6
VELOCITY_GAIN = 1.0
IK_ITERATIONS = 100
IK_RESIDUAL = 1e-5
IK_ROUNDS = 20
IK_POSITION_TOLERANCE = 5e-5
IK_ANGLE_TOLERANCE = 5e-4


@dataclass(frozen=True)
class IKSolution:
    """Arm joint positions (rad) for a pose and how far their FK lands from it (m, rad)."""

    q: np.ndarray
    position_error: float
    angle_error: float

    def ok(self, position: float = 1e-3, angle: float = 1e-2) -> bool:
        return self.position_error <= position and self.angle_error <= angle


def urdf(visuals: str = "meshes") -> str:
    """The Panda's URDF with its visual ``meshes`` (pybullet_data's), or with its collision
    ``hulls`` for visuals too: the same robot, a 480×360 frame of the beam cell in 58–62 ms
    instead of 94–108 (pybullet's tiny renderer, beside a running test suite). The hulls'
    URDF is written once to the body cache."""
    if visuals == "meshes":
        return URDF
    if visuals != "hulls":
        raise SimulationError(f"robot visuals are meshes or hulls, not {visuals!r}")
    source = Path(pybullet_data.getDataPath()) / URDF
    text = re.sub(r"<visual>.*?</visual>", lambda m: m.group(0).replace("meshes/visual/", "meshes/collision/"),
                  source.read_text(), flags=re.S).replace("package://", f"{source.parent}/")
    path = cache_dir() / f"panda-hulls-{hashlib.sha256(text.encode()).hexdigest()[:12]}.urdf"
    if not path.is_file():
        write_atomic(path, text)
    return str(path)


class Panda:
    """The robot as body ``name`` of the world's ``physics``, base fixed at the origin; ``visuals``
    as in :func:`urdf`."""

    def __init__(self, physics: Physics, home: tuple[float, ...] = HOME, finger_gap: float = 2 * FINGER_OPEN,
                 name: str = "panda", visuals: str = "meshes"):
        self.physics, self.name = physics, name
        bullet = physics.bullet
        self.uid = physics.load_urdf(name, urdf(visuals), fixed=True)
        info = [bullet.getJointInfo(self.uid, j) for j in ARM]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.max_force = np.array([i[10] for i in info])
        self.max_velocity = np.array([i[11] for i in info])
        self.home = np.asarray(home, float)
        physics.reset_joints(name, ARM, self.home)
        physics.reset_joints(name, FINGERS, [finger_gap / 2] * len(FINGERS))
        physics.couple(name, FINGERS[0], FINGERS[1], ratio=1, erp=0.1, max_force=50)
        bullet.setJointMotorControl2(self.uid, FINGERS[1], bullet.VELOCITY_CONTROL, force=0)
        self._motors = bullet.setJointMotorControlArray
        self._motor = bullet.setJointMotorControl2
        self._position_control = bullet.POSITION_CONTROL
        self.target = self.home.copy()
        self.finger_target = finger_gap / 2
        self.command(self.home)
        self.command_fingers(finger_gap)
        self._ik = Physics()
        """A kinematic copy of the robot in a world of its own, for IK and FK."""
        self._ik_uid = self._ik.load_urdf(name, urdf("hulls"), fixed=True)
        self._ik_reset = self._ik.bullet.resetJointStatesMultiDof
        self._ik_solve = self._ik.bullet.calculateInverseKinematics
        self._ik_link = self._ik.bullet.getLinkState

    def close(self) -> None:
        """Close the kinematic copy's world (the robot's own world belongs to its owner)."""
        self._ik.close()

    # -- state ----------------------------------------------------------------
    def q(self) -> np.ndarray:
        """Arm joint positions (rad)."""
        return self.physics.joint_positions(self.name, ARM)

    def qd(self) -> np.ndarray:
        """Arm joint velocities (rad/s)."""
        return self.physics.joint_velocities(self.name, ARM)

    def ee_pose(self) -> Pose:
        """World pose of the grasp target (link 11)."""
        return self.physics.link_pose(self.name, EE_LINK)

    def finger_width(self) -> float:
        """Gap between the finger pads (m)."""
        return float(sum(self.physics.joint_positions(self.name, FINGERS)))

    # -- commands -------------------------------------------------------------
    def command(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Joint position targets (rad) with optional velocity feed-forward (rad/s)."""
        q = np.clip(np.asarray(q, float), self.lower, self.upper)
        self.target = q
        velocities = np.zeros(7) if qd is None else np.asarray(qd, float)
        self._motors(self.uid, ARM, self._position_control, targetPositions=q.tolist(),
                     targetVelocities=velocities.tolist(), forces=self.max_force.tolist(),
                     positionGains=[POSITION_GAIN] * 7, velocityGains=[VELOCITY_GAIN] * 7)

    def command_fingers(self, width: float, force: float = FINGER_FORCE) -> None:
        """Drive the finger gap towards ``width`` (m) with at most ``force`` (N)."""
        half = float(np.clip(width / 2, 0.0, FINGER_OPEN))
        self.finger_target = half
        self._motor(self.uid, FINGERS[0], self._position_control, targetPosition=half, force=force, maxVelocity=0.1)

    # -- kinematics -----------------------------------------------------------
    def fk(self, q: np.ndarray) -> Pose:
        """Grasp-target pose for arm joints ``q`` (computed on the kinematic copy)."""
        self._ik_reset(self._ik_uid, ARM, [[float(v)] for _, v in zip(ARM, q, strict=True)])
        s = self._ik_link(self._ik_uid, EE_LINK, computeForwardKinematics=True)
        return Pose.from_quaternion(s[4], s[5])

    def ik(self, pose: Pose, seed: np.ndarray | None = None, posture: np.ndarray | None = None) -> IKSolution:
        """Arm joints that put the grasp target at ``pose`` (world frame).

        pybullet's damped least squares (``maxNumIterations=100``,
        ``residualThreshold=1e-5``; never ``IK_SDLS``) restarted from its own answer
        until the FK residual is below 0.05 mm and 0.03°. ``seed`` (default: the
        current joints) is the start; ``posture``, when given, is first used as the
        null-space rest pose so that the redundancy is resolved towards it.
        """
        q = np.asarray(self.q() if seed is None else seed, float)
        position, orientation = list(pose.translation), list(pose.quaternion_xyzw())
        best: IKSolution | None = None
        for round_ in range(IK_ROUNDS):
            self._ik_reset(self._ik_uid, ARM, [[float(v)] for _, v in zip(ARM, q, strict=True)])
            extra = {}
            if posture is not None and round_ == 0:
                extra = dict(lowerLimits=[*self.lower, 0, 0], upperLimits=[*self.upper, 0.04, 0.04],
                             jointRanges=[*(self.upper - self.lower), 0.04, 0.04],
                             restPoses=[*np.asarray(posture, float), 0.02, 0.02])
            out = self._ik_solve(self._ik_uid, EE_LINK, position, orientation, maxNumIterations=IK_ITERATIONS,
                                 residualThreshold=IK_RESIDUAL, **extra)
            q = np.clip(np.asarray(out[:7], float), self.lower, self.upper)
            d, a = pose_error(self.fk(q), pose)
            if best is None or d + 0.1 * a < best.position_error + 0.1 * best.angle_error:
                best = IKSolution(q, d, a)
            if d <= IK_POSITION_TOLERANCE and a <= IK_ANGLE_TOLERANCE:
                break
        assert best is not None
        return best

    def ik_checked(self, pose: Pose, seed: np.ndarray | None = None, posture: np.ndarray | None = None,
                   tolerance: float = 1e-3) -> np.ndarray:
        """IK from ``seed``, then from the home posture and the other ``SEED_POSTURES``; the
        converged solution nearest the seed wins. Raises ``SimulationError`` when none converges."""
        start = np.asarray(self.q() if seed is None else seed, float)
        candidates = [self.ik(pose, start, posture)]
        if not candidates[0].ok(IK_POSITION_TOLERANCE * 4, IK_ANGLE_TOLERANCE * 4):
            for other in SEED_POSTURES:
                candidates.append(self.ik(pose, np.asarray(other), np.asarray(other)))
        good = [c for c in candidates if c.ok(tolerance, 10 * tolerance)]
        if good:
            return min(good, key=lambda c: float(np.max(np.abs(c.q - start)))).q
        solution = min(candidates, key=lambda c: c.position_error)
        if not solution.ok(tolerance, 10 * tolerance):
            raise SimulationError(f"pose {pose.as_dict()} is out of the Panda's reach: IK stops "
                                  f"{solution.position_error * 1000:.1f} mm / "
                                  f"{np.degrees(solution.angle_error):.2f} deg away")
        return solution.q
