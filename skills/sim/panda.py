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
robot in a private DIRECT client, so solving never disturbs the simulated robot.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pybullet as pb
import pybullet_data

from joinery.se3 import Pose
from joinery.errors import SimulationError

from joinery.se3 import pose_error


log = logging.getLogger(__name__)

URDF = "franka_panda/panda.urdf"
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


class Panda:
    """The robot in the world's pybullet client (``client``), base fixed at the origin."""

    def __init__(self, client: int, home: tuple[float, ...] = HOME, finger_gap: float = 2 * FINGER_OPEN):
        self.client = client
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        self.uid = pb.loadURDF(URDF, [0, 0, 0], useFixedBase=True, physicsClientId=client)
        info = [pb.getJointInfo(self.uid, j, physicsClientId=client) for j in ARM]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])
        self.max_force = np.array([i[10] for i in info])
        self.max_velocity = np.array([i[11] for i in info])
        self.home = np.asarray(home, float)
        for j, q in zip(ARM, self.home):
            pb.resetJointState(self.uid, j, q, physicsClientId=client)
        for j in FINGERS:
            pb.resetJointState(self.uid, j, finger_gap / 2, physicsClientId=client)
        gear = pb.createConstraint(self.uid, FINGERS[0], self.uid, FINGERS[1], pb.JOINT_GEAR, [1, 0, 0],
                                   [0, 0, 0], [0, 0, 0], physicsClientId=client)
        pb.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50, physicsClientId=client)
        pb.setJointMotorControl2(self.uid, FINGERS[1], pb.VELOCITY_CONTROL, force=0, physicsClientId=client)
        self.target = self.home.copy()
        self.finger_target = finger_gap / 2
        self.command(self.home)
        self.command_fingers(finger_gap)
        self._ik = pb.connect(pb.DIRECT)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self._ik)
        self._ik_uid = pb.loadURDF(URDF, [0, 0, 0], useFixedBase=True, physicsClientId=self._ik)

    def close(self) -> None:
        if self._ik >= 0:
            pb.disconnect(self._ik)
            self._ik = -1

    # -- state ----------------------------------------------------------------
    def q(self) -> np.ndarray:
        """Arm joint positions (rad)."""
        return np.array([s[0] for s in pb.getJointStates(self.uid, ARM, physicsClientId=self.client)])

    def qd(self) -> np.ndarray:
        """Arm joint velocities (rad/s)."""
        return np.array([s[1] for s in pb.getJointStates(self.uid, ARM, physicsClientId=self.client)])

    def ee_pose(self) -> Pose:
        """World pose of the grasp target (link 11)."""
        s = pb.getLinkState(self.uid, EE_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        return Pose.from_quaternion(s[4], s[5])

    def finger_width(self) -> float:
        """Gap between the finger pads (m)."""
        return float(sum(s[0] for s in pb.getJointStates(self.uid, FINGERS, physicsClientId=self.client)))

    # -- commands -------------------------------------------------------------
    def command(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Joint position targets (rad) with optional velocity feed-forward (rad/s)."""
        q = np.clip(np.asarray(q, float), self.lower, self.upper)
        self.target = q
        velocities = np.zeros(7) if qd is None else np.asarray(qd, float)
        pb.setJointMotorControlArray(self.uid, ARM, pb.POSITION_CONTROL, targetPositions=q.tolist(),
                                     targetVelocities=velocities.tolist(), forces=self.max_force.tolist(),
                                     positionGains=[POSITION_GAIN] * 7, velocityGains=[VELOCITY_GAIN] * 7,
                                     physicsClientId=self.client)

    def command_fingers(self, width: float, force: float = FINGER_FORCE) -> None:
        """Drive the finger gap towards ``width`` (m) with at most ``force`` (N)."""
        half = float(np.clip(width / 2, 0.0, FINGER_OPEN))
        self.finger_target = half
        pb.setJointMotorControl2(self.uid, FINGERS[0], pb.POSITION_CONTROL, targetPosition=half, force=force,
                                 maxVelocity=0.1, physicsClientId=self.client)

    # -- kinematics -----------------------------------------------------------
    def fk(self, q: np.ndarray) -> Pose:
        """Grasp-target pose for arm joints ``q`` (computed on the kinematic copy)."""
        for j, v in zip(ARM, q):
            pb.resetJointState(self._ik_uid, j, float(v), physicsClientId=self._ik)
        s = pb.getLinkState(self._ik_uid, EE_LINK, computeForwardKinematics=True, physicsClientId=self._ik)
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
            for j, v in zip(ARM, q):
                pb.resetJointState(self._ik_uid, j, float(v), physicsClientId=self._ik)
            extra = {}
            if posture is not None and round_ == 0:
                extra = dict(lowerLimits=[*self.lower, 0, 0], upperLimits=[*self.upper, 0.04, 0.04],
                             jointRanges=[*(self.upper - self.lower), 0.04, 0.04],
                             restPoses=[*np.asarray(posture, float), 0.02, 0.02])
            out = pb.calculateInverseKinematics(self._ik_uid, EE_LINK, position, orientation,
                                                maxNumIterations=IK_ITERATIONS, residualThreshold=IK_RESIDUAL,
                                                physicsClientId=self._ik, **extra)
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
