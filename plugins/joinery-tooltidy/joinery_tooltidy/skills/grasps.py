"""The Panda's task-oriented grasps of a perceived tool: Algorithm 1 with the Panda hand, in the arm's frame.

Synthesis (``perception.grasping.planner.plan_task_grasp`` with the hand model
``perception/grasping/hands/panda.yaml``) gives each grasp as the world pose of the hand's
base link ``panda_hand``; the cell commands the Panda by its grasp target
``panda_grasptarget`` (``world.gripper_pose()``: z along the approach, the fingers closing
along y), a link of the same URDF fixed to the hand. So the grasp target at a grasp is
``grasp.pose @ hand.link_poses(q)["panda_grasptarget"]``, and the finger gap is the sum of
the two finger joints ``q`` at the grasp's amplitude (at contact) or at its ``opening``
amplitude (on the approach). The two fingers are alike: a grasp turned half a turn about
the gripper's z is the same grasp, tried when the first is out of the arm's reach.

World frame, metres. Candidates come best first: the refined best grasp, then the other
candidates by score, near-duplicates left out; only those approached from above (the
gripper's z at most ``MAX_TILT`` from straight down) are kept.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

from joinery.errors import SimulationError
from joinery.perception.grasping.grasp import Grasp
from joinery.perception.grasping.hand import Hand
from joinery.perception.grasping.planner import GraspingConfig, plan_task_grasp
from joinery.perception.scan import PerceivedObject
from joinery.se3 import Pose, pose_error
from joinery.skills.sim.panda import Panda

log = logging.getLogger(__name__)

HAND = "panda"
GRASP_TARGET = "panda_grasptarget"
MAX_TILT = math.radians(60.0)
"""Largest angle between the gripper's approach (its z) and straight down."""
SAME_POSITION, SAME_ANGLE = 0.005, math.radians(10.0)
"""Candidates closer than this (m, rad) to a better one are the same grasp."""
SHOULDER = np.array([0.0, 0.0, 0.333])
"""The Panda's shoulder (joint 2) in the world frame (m)."""
REACH = 0.86
"""The Panda's reach from its shoulder (m, 855 mm by its data sheet)."""
HALF_TURN = Pose.from_rotation(np.diag([-1.0, -1.0, 1.0]))


@cache
def panda_hand() -> Hand:
    """The Panda hand model of grasp synthesis (loaded once)."""
    return Hand.load(HAND)


@dataclass(frozen=True)
class PandaGrasp:
    """One candidate for the Panda: the grasp target at the grasp (``pose``) and ``back`` metres
    back along its z (``approach``, the pregrasp), the finger gap at contact and on the
    approach (m), the score (Eq. 4), the rank among the plan's candidates (0: the refined best)
    and the synthesis grasp (hand base pose, predicted contacts in the world frame)."""

    pose: Pose
    approach: Pose
    gap: float
    opening: float
    score: float
    rank: int
    grasp: Grasp

    def turned(self) -> PandaGrasp:
        """The same grasp with the gripper turned half a turn about its z (fingers swapped)."""
        return PandaGrasp(self.pose @ HALF_TURN, self.approach @ HALF_TURN, self.gap, self.opening, self.score,
                          self.rank, self.grasp)


@dataclass(frozen=True)
class GraspChoice:
    """The candidates of one plan for ``task``, best first (from above only), how many synthesis
    found, and the planning time (s, wall clock)."""

    task: str
    grasps: tuple[PandaGrasp, ...]
    found: int
    seconds: float


def _gap(hand: Hand, grasp: Grasp, amplitude: float) -> float:
    return float(np.sum(hand.joint_positions(grasp.eigengrasp, amplitude)))


def panda_grasp(grasp: Grasp, rank: int, back: float) -> PandaGrasp:
    """A synthesis grasp of the Panda hand as the arm's grasp target and pregrasp ``back`` m behind it."""
    hand = panda_hand()
    target = hand.link_poses(hand.joint_positions(grasp.eigengrasp, grasp.amplitude))[GRASP_TARGET]
    pose = grasp.pose @ Pose.from_matrix(target)
    approach = pose.shifted(-back * pose.axis(2))
    return PandaGrasp(pose, approach, _gap(hand, grasp, grasp.amplitude), _gap(hand, grasp, grasp.opening),
                      grasp.score, rank, grasp)


def from_above(grasp: PandaGrasp) -> bool:
    """Whether the gripper approaches within ``MAX_TILT`` of straight down."""
    return float(-grasp.pose.axis(2)[2]) >= math.cos(MAX_TILT)


def _same(a: PandaGrasp, b: PandaGrasp) -> bool:
    d, angle = pose_error(a.pose, b.pose)
    return d < SAME_POSITION and min(angle, pose_error(a.turned().pose, b.pose)[1]) < SAME_ANGLE


def panda_grasps(perceived: PerceivedObject, task: str, seed: int = 0, back: float = 0.10,
                 config: GraspingConfig | None = None) -> GraspChoice:
    """Plan grasps of the perceived object for ``task`` (``baseline``, ``stability``, ``handover``)
    and give the Panda's candidates from above, best first (``PerceptionError`` when synthesis
    finds none)."""
    plan, _ = plan_task_grasp(perceived, task, panda_hand(), config, seed)
    ranked = [plan.best, *plan.candidates]
    kept: list[PandaGrasp] = []
    for rank, grasp in enumerate(ranked):
        candidate = panda_grasp(grasp, rank, back)
        if from_above(candidate) and not any(_same(candidate, k) for k in kept):
            kept.append(candidate)
    log.info("%s grasps of a %s: %d found, %d from above, best %.3f, %.2f s", task, perceived.object_class,
             len(plan.candidates), len(kept), kept[0].score if kept else 0.0, plan.seconds)
    return GraspChoice(task, tuple(kept), len(plan.candidates), plan.seconds)


def reachable(panda: Panda, grasp: PandaGrasp, lift: float = 0.0,
              then: Callable[[Pose], Sequence[Pose]] | None = None) -> PandaGrasp | None:
    """The grasp (or the same grasp turned half a turn) whose pregrasp, grasp and lifted poses
    (``lift`` m straight up) the arm reaches (``panda.ik_checked``; the grasp from the pregrasp's
    joints without a large jump), and then the gripper poses ``then(grasp pose)`` the held tool
    must be brought to (a stow's release poses: the look-ahead), the turn nearer the arm's joints
    first; None when neither is. Poses farther than ``REACH`` from the shoulder are out of reach
    without solving."""
    if max(float(np.linalg.norm(p.position - SHOULDER)) for p in (grasp.pose, grasp.approach)) > REACH:
        return None
    lifted = np.array([0.0, 0.0, lift])
    out: list[tuple[float, PandaGrasp]] = []
    for option in (grasp, grasp.turned()):
        try:
            at_approach = panda.ik_checked(option.approach)
            at_grasp = panda.ik_checked(option.pose, seed=at_approach)
            seed = panda.ik_checked(option.pose.shifted(lifted), seed=at_grasp) if lift > 0 else at_grasp
            for later in then(option.pose) if then is not None else ():
                seed = panda.ik_checked(later, seed=seed)
        except SimulationError:
            continue
        if float(np.max(np.abs(at_grasp - at_approach))) < 1.0:
            out.append((float(np.max(np.abs(at_approach - panda.q()))), option))
    return min(out, key=lambda o: o[0])[1] if out else None
