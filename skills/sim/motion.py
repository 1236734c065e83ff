"""Jerk-limited motion: ruckig joint trajectories and Cartesian straight lines.

Joint motions are chains of state-to-state ruckig segments computed offline
(``Ruckig.calculate``); every segment starts and ends at rest at a waypoint, so
no intermediate-waypoint (cloud) service is needed and each segment's position
extrema are checked against the joint limits. Cartesian paths (a straight
line between two poses, positions lerped and orientations slerped, or an arc about
a vertical axis) are timed by a one-dimensional ruckig profile of their length;
converting them to joints (IK every control period) is the caller's business.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits: velocity (rad/s), acceleration (rad/s²), jerk (rad/s³), range (rad)."""

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    @staticmethod
    def scaled(max_velocity: np.ndarray, lower: np.ndarray, upper: np.ndarray, speed: float = 0.6,
               acceleration: float = 4.0, jerk: float = 40.0) -> JointLimits:
        n = len(max_velocity)
        return JointLimits(tuple(float(v) * speed for v in max_velocity), (acceleration,) * n, (jerk,) * n,
                           tuple(map(float, lower)), tuple(map(float, upper)))


@dataclass(frozen=True)
class LineLimits:
    """Limits along a Cartesian path: speed (m/s), acceleration (m/s²), jerk (m/s³); rotation
    counts as ``radius`` metres per radian."""

    velocity: float = 0.25
    acceleration: float = 1.0
    jerk: float = 10.0
    radius: float = 0.15


class JointTrajectory:
    """Rest-to-rest ruckig segments through joint waypoints; ``at(t)`` gives (q, qd)."""

    def __init__(self, waypoints: Sequence[np.ndarray], limits: JointLimits):
        if len(waypoints) < 2:
            raise SimulationError("a joint trajectory needs a start and at least one waypoint")
        self.segments: list[Trajectory] = []
        self.starts: list[float] = []
        t = 0.0
        for a, b in pairwise(waypoints):
            segment = _segment(np.asarray(a, float), np.asarray(b, float), limits)
            self.starts.append(t)
            self.segments.append(segment)
            t += segment.duration
        self.duration = t
        self.final = np.asarray(waypoints[-1], float)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        if t >= self.duration:
            return self.final.copy(), np.zeros_like(self.final)
        index = max(i for i, s in enumerate(self.starts) if s <= t)
        position, velocity, _ = self.segments[index].at_time(t - self.starts[index])
        return np.asarray(position), np.asarray(velocity)


def _segment(a: np.ndarray, b: np.ndarray, limits: JointLimits) -> Trajectory:
    n = len(a)
    inp = InputParameter(n)
    inp.current_position = a.tolist()
    inp.current_velocity = [0.0] * n
    inp.current_acceleration = [0.0] * n
    inp.target_position = b.tolist()
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = list(limits.velocity)
    inp.max_acceleration = list(limits.acceleration)
    inp.max_jerk = list(limits.jerk)
    trajectory = Trajectory(n)
    result = Ruckig(n).calculate(inp, trajectory)
    if result not in (Result.Working, Result.Finished):
        raise SimulationError(f"ruckig cannot time the segment {np.round(a, 3)} -> {np.round(b, 3)}: {result}")
    for j, extrema in enumerate(trajectory.position_extrema):
        if extrema.min < limits.lower[j] - 1e-4 or extrema.max > limits.upper[j] + 1e-4:
            raise SimulationError(f"segment to {np.round(b, 3)} leaves the range of joint {j}: "
                                  f"[{extrema.min:.3f}, {extrema.max:.3f}]")
    return trajectory


def interpolate(a: Pose, b: Pose, s: float) -> Pose:
    """The pose a fraction ``s`` (0..1) of the way from ``a`` to ``b`` (lerp and slerp)."""
    s = float(np.clip(s, 0.0, 1.0))
    position = (1 - s) * a.position + s * b.position
    qa, qb = np.asarray(a.quaternion_xyzw()), np.asarray(b.quaternion_xyzw())
    if qa @ qb < 0:
        qb = -qb
    dot = float(np.clip(qa @ qb, -1.0, 1.0))
    if dot > 0.9995:
        q = qa + s * (qb - qa)
    else:
        theta = np.arccos(dot)
        q = (np.sin((1 - s) * theta) * qa + np.sin(s * theta) * qb) / np.sin(theta)
    return Pose.from_quaternion(position, q)


class TimedPath:
    """A path of poses ``pose_at(s)`` (s in 0..1) of ``length`` metres, timed jerk-limited."""

    def __init__(self, pose_at: Callable[[float], Pose], length: float, limits: LineLimits = LineLimits()):
        self.pose_at = pose_at
        self.length = float(length)
        self.duration = 0.0
        self._profile: Trajectory | None = None
        if self.length > 1e-9:
            inp = InputParameter(1)
            inp.current_position, inp.target_position = [0.0], [self.length]
            inp.max_velocity, inp.max_acceleration = [limits.velocity], [limits.acceleration]
            inp.max_jerk = [limits.jerk]
            self._profile = Trajectory(1)
            result = Ruckig(1).calculate(inp, self._profile)
            if result not in (Result.Working, Result.Finished):
                raise SimulationError(f"ruckig cannot time a path of {self.length:.3f} m: {result}")
            self.duration = self._profile.duration

    def fraction(self, t: float) -> float:
        """Path parameter (0..1) at time ``t`` (s)."""
        if self._profile is None or t >= self.duration:
            return 1.0
        return float(self._profile.at_time(max(t, 0.0))[0][0]) / self.length

    def at(self, t: float) -> Pose:
        return self.pose_at(self.fraction(t))


def line(start: Pose, goal: Pose, limits: LineLimits = LineLimits()) -> TimedPath:
    """Straight line from ``start`` to ``goal`` (positions lerped, orientations slerped)."""
    length = float(np.linalg.norm(goal.position - start.position)) + limits.radius * pose_error(start, goal)[1]
    return TimedPath(lambda s: interpolate(start, goal, s), length, limits)


def arc(start: Pose, pivot: np.ndarray, angle: float, limits: LineLimits = LineLimits()) -> TimedPath:
    """Rotation of ``start`` by ``angle`` (rad) about the vertical axis through ``pivot`` (world)."""
    pivot = np.asarray(pivot, float)
    lever = float(np.linalg.norm((start.position - pivot)[:2]))

    def pose_at(s: float) -> Pose:
        return rotate_about_z(start, pivot, s * angle)

    return TimedPath(pose_at, abs(angle) * max(lever, limits.radius), limits)


def rotate_about_z(pose: Pose, pivot: np.ndarray, angle: float) -> Pose:
    """``pose`` turned by ``angle`` (rad) about the world-vertical axis through ``pivot``."""
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    m[:3, 3] = pivot - m[:3, :3] @ pivot
    return Pose.from_matrix(m) @ pose
