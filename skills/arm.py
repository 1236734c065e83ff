"""Arm motion helpers for skills in any Panda cell: generators that yield once per control period.

Each helper commands the Panda, yields (the executive then steps the world) and
returns what happened. Gripper poses are world-frame grasp-target poses. They take
any ``ArmContext`` (the beam cell's ``SkillContext``, a task domain's own context):
a world with a Panda, the control period and the arm's ``ArmSettings``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np

from joinery.se3 import Pose, pose_error

from .sim.motion import JointLimits, JointTrajectory, LineLimits, TimedPath, interpolate, line
from .sim.panda import HOME, Panda

T = TypeVar("T")
Gen = Generator[None, None, T]

PATH_IK_TOLERANCE = 0.002
"""A Cartesian path stops when IK cannot follow it closer than this (m)."""
PATH_JOINT_STEP = 0.1
"""A Cartesian path stops when IK jumps further than this (rad) in one control period."""


@dataclass(frozen=True)
class ArmSettings:
    """Tolerances (m, rad), speeds and openings of the arm helpers, in any cell."""

    position_tolerance: float = 0.002
    """Largest position error of a placed object or reached pose (m)."""
    angle_tolerance: float = math.radians(2.0)
    reach_tolerance: float = 0.003
    """Largest gripper position error after a free motion (m)."""
    joint_speed: float = 0.6
    """Fraction of the Panda's joint velocity limits used by free motions."""
    free_speed: float = 0.25
    """Speed of Cartesian free motions (m/s)."""
    insert_speed: float = 0.04
    """Speed of insertions and pushes (m/s)."""
    low_height: float = 0.06
    """Below this gripper height (m) motions start and end with vertical Cartesian lines."""
    hover: float = 0.05
    """Height of those vertical lines (m)."""
    finger_margin: float = 0.006
    """Opening beyond an object's width before a grasp (m)."""
    ready_gap: float = 0.020
    """Width of the widest thing a free hand must be ready to take between its fingers (m)."""
    timeout: float = 20.0
    """Longest a single skill runs (simulated s)."""


class ArmWorld(Protocol):
    """A cell with a Panda: what the helpers read and command."""

    panda: Panda

    def gripper_pose(self) -> Pose: ...

    def pose(self, name: str) -> Pose: ...


class ArmContext(Protocol):
    """What the helpers run with: the world, its control period (s) and the arm settings."""

    @property
    def world(self) -> ArmWorld: ...

    @property
    def dt(self) -> float: ...

    @property
    def settings(self) -> ArmSettings: ...


@dataclass(frozen=True)
class PathResult:
    """How a Cartesian path ended: ``reached`` its end, or stopped (``message`` says why)."""

    reached: bool
    message: str = ""
    force: float = 0.0


def ready_width(context: ArmContext) -> float:
    """Finger gap kept whenever nothing is held: the ready gap with margin on both sides."""
    return context.settings.ready_gap + 2 * context.settings.finger_margin


def wait(context: ArmContext, seconds: float) -> Gen[None]:
    for _ in range(max(1, round(seconds / context.dt))):
        yield


def settle(context: ArmContext, max_time: float = 0.5, tolerance: float = 1e-3) -> Gen[bool]:
    """Wait until the arm is at its joint targets and at rest."""
    panda = context.world.panda
    for _ in range(max(1, round(max_time / context.dt))):
        if np.max(np.abs(panda.q() - panda.target)) < tolerance and np.max(np.abs(panda.qd())) < 0.02:
            return True
        yield
    return False


def joint_limits(context: ArmContext) -> JointLimits:
    panda = context.world.panda
    return JointLimits.scaled(panda.max_velocity, panda.lower, panda.upper, speed=context.settings.joint_speed)


def joint_move(context: ArmContext, goal: Pose) -> Gen[None]:
    """Jerk-limited joint motion to the IK solution of ``goal`` (raises when out of reach)."""
    panda = context.world.panda
    start = np.clip(panda.q(), panda.lower, panda.upper)
    target = panda.ik_checked(goal, seed=start, posture=np.asarray(HOME))
    trajectory = JointTrajectory([start, target], joint_limits(context))
    t = 0.0
    while t < trajectory.duration:
        t += context.dt
        q, qd = trajectory.at(t)
        panda.command(q, qd)
        yield
    yield from settle(context)


def commanded_pose(context: ArmContext) -> Pose:
    """Where the arm's joint targets put the gripper."""
    return context.world.panda.fk(context.world.panda.target)


def follow_path(context: ArmContext, path: TimedPath, *,
                comply: Callable[[], np.ndarray] | None = None,
                stop: Callable[[], str | None] | None = None) -> Gen[PathResult]:
    """Drive the gripper along ``path``, IK every control period.

    ``comply()`` returns an offset (m, world) added to the path (an admittance
    yielding to contact); ``stop()`` returns a reason to stop early, or None.
    """
    panda = context.world.panda
    q_prev = panda.target.copy()
    t = 0.0
    while True:
        t += context.dt
        pose = path.at(t)
        if comply is not None:
            pose = pose.shifted(comply())
        solution = panda.ik(pose, seed=q_prev)
        if not solution.ok(PATH_IK_TOLERANCE, 10 * PATH_IK_TOLERANCE):
            return PathResult(False, f"out of reach at {np.round(pose.position, 4).tolist()} "
                                     f"({solution.position_error * 1000:.1f} mm)")
        jump = float(np.max(np.abs(solution.q - q_prev)))
        if jump > PATH_JOINT_STEP:
            return PathResult(False, f"IK jumps {jump:.2f} rad at {np.round(pose.position, 4).tolist()}")
        panda.command(solution.q, (solution.q - q_prev) / context.dt)
        q_prev = solution.q
        yield
        if stop is not None:
            reason = stop()
            if reason:
                return PathResult(False, reason)
        if t >= path.duration:
            return PathResult(True)


def line_move(context: ArmContext, goal: Pose, limits: LineLimits, **options) -> Gen[PathResult]:
    """Straight Cartesian line from the commanded gripper pose to ``goal``."""
    result = yield from follow_path(context, line(commanded_pose(context), goal, limits), **options)
    if result.reached:
        yield from settle(context)
    return result


def free_limits(context: ArmContext) -> LineLimits:
    return LineLimits(velocity=context.settings.free_speed)


def insert_limits(context: ArmContext) -> LineLimits:
    return LineLimits(velocity=context.settings.insert_speed, acceleration=0.5, jerk=5.0)


def move_to(context: ArmContext, goal: Pose) -> Gen[PathResult]:
    """Go to ``goal`` exactly: joint motions high up, vertical lines near the table.

    Far from the table a jerk-limited joint motion; a start or goal lower than
    ``low_height`` is left or reached by a vertical line of ``hover`` metres; two
    low poses are joined by lifting, a level line and lowering (the open fingers
    never sweep sideways through a beam between them).
    """
    s = context.settings
    start = commanded_pose(context)
    up = np.array([0.0, 0.0, s.hover])
    start_low, goal_low = start.position[2] < s.low_height, goal.position[2] < s.low_height
    if start_low and goal_low:
        if float(np.linalg.norm((goal.position - start.position)[:2])) < 1e-3:
            return (yield from line_move(context, goal, free_limits(context)))
        height = max(start.position[2], goal.position[2]) + s.hover
        for via in (start.shifted(np.array([0.0, 0.0, height - start.position[2]])),
                    goal.shifted(np.array([0.0, 0.0, height - goal.position[2]])), goal):
            result = yield from line_move(context, via, free_limits(context))
            if not result.reached:
                return result
        return result
    if start_low:
        result = yield from line_move(context, start.shifted(up), free_limits(context))
        if not result.reached:
            return result
    if goal_low:
        yield from joint_move(context, goal.shifted(up))
        return (yield from line_move(context, goal, free_limits(context)))
    yield from joint_move(context, goal)
    return PathResult(True)


def servo(context: ArmContext, goal: Pose, speed: float, tolerance: float, max_time: float) -> Gen[bool]:
    """Closed-loop approach of the gripper to ``goal`` from the measured pose."""
    panda = context.world.panda
    world = context.world
    for _ in range(max(1, round(max_time / context.dt))):
        current = world.gripper_pose()
        d, a = pose_error(current, goal)
        if d <= tolerance and a <= 10 * tolerance:
            return True
        step = min(1.0, speed * context.dt / max(d, 1e-9))
        commanded = commanded_pose(context)
        target = interpolate(commanded, goal, step)
        solution = panda.ik(target, seed=panda.target)
        panda.command(solution.q)
        yield
    return False


def open_fingers(context: ArmContext, width: float, max_time: float = 1.0) -> Gen[float]:
    panda = context.world.panda
    panda.command_fingers(width)
    for _ in range(max(1, round(max_time / context.dt))):
        yield
        if abs(panda.finger_width() - width) < 5e-4:
            break
    return panda.finger_width()


def close_fingers(context: ArmContext, max_time: float = 1.5, attach: Callable[[], object] | None = None
                  ) -> Gen[float]:
    """Close the coupled fingers until they stall on something or shut; returns the gap (m).

    With ``attach`` (e.g. ``lambda: world.grasp(thing)``), called every control period while
    closing: closing stops as soon as it returns a true value (it attached what the fingers hold).
    """
    panda = context.world.panda
    panda.command_fingers(0.0)
    last, still = panda.finger_width(), 0
    for _ in range(max(1, round(max_time / context.dt))):
        yield
        if attach is not None and attach():
            break
        width = panda.finger_width()
        still = still + 1 if abs(width - last) < 2e-5 else 0
        last = width
        if still >= 8 or width < 5e-4:
            break
    return panda.finger_width()


def grip_transform(context: ArmContext, thing: str) -> Pose:
    """The gripper's pose in the thing's frame, as measured now."""
    return context.world.pose(thing).inverse() @ context.world.gripper_pose()


def correct_held(context: ArmContext, thing: str, target: Pose, limits: LineLimits,
                 rounds: int = 3) -> Gen[tuple[float, float]]:
    """Small corrective lines moving the held thing onto ``target``; returns the final error."""
    world = context.world
    for _ in range(rounds):
        d, a = pose_error(world.pose(thing), target)
        if d <= context.settings.position_tolerance / 4 and a <= context.settings.angle_tolerance / 4:
            break
        delta = target @ world.pose(thing).inverse()
        result = yield from line_move(context, delta @ commanded_pose(context), limits)
        if not result.reached:
            break
    return pose_error(world.pose(thing), target)
