"""Turning a tool that lies on its side back over, before it is picked up for a stow.

A grasp keeps a tool as it lies: one that fell on its side (a dropped brush rests on its head's
side and its handle, tilted 73°) would be carried so and left on its side in its pocket,
standing too high. Perception sees it by its height: it stands ``ON_ITS_SIDE`` higher than the
lowest any tool of its pocket was perceived at (``Belief.lying``: its height lying flat).

``turn_over``: a stability grasp (Algorithm 1 on the tool as perceived), lifted, the gripper
turned ``TURN`` about the tool's long axis (its perceived yaw) back the way it fell (``fell``,
from its profiles), at ``TURN_HEIGHT`` (the Panda hand, turned so, reaches 10.5 cm below its
grasp target), where the fingers let the tool go; it falls on its broad face. The gripper then
backs out along its approach axis. The landing is physics: the tool can topple off the lower
finger as it opens, so a tool still on its side is turned again. World frame, metres.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from itertools import islice

import numpy as np
from scipy.spatial.transform import Rotation

from joinery.errors import PerceptionError, SimulationError
from joinery.se3 import Pose
from joinery.skills.arm import Gen, commanded_pose, free_limits, joint_move, line_move, open_fingers, wait
from joinery.skills.sim.panda import Panda

from ..perception.belief import Belief, PerceivedTool
from .context import TidyContext
from .grasps import PandaGrasp, panda_grasps, reachable
from .handling import attempt, lift

log = logging.getLogger(__name__)

ON_ITS_SIDE = 0.003
"""A tool standing this much (m) higher than lying flat lies on its side (brushes: 5 to 11 mm; a tool
perceived again lying flat: within 0.2 mm)."""
TURN = math.radians(75.0)
"""How far the gripper turns the tool about its long axis: back the way it fell (``fell``), or when
its profiles do not tell, either way (the first the arm reaches). A brush on its side lies at 73°."""
TURN_HEIGHT = 0.12
"""The grasp target's height (m) when the tool is let go, turned (the hand reaches 10.5 cm below it)."""
LANDING = 0.5
"""Seconds the open fingers wait for the tool to land before backing out (they would knock it)."""
BACK_OUT = 0.06
"""How far (m) the gripper backs out along its approach axis after letting go."""
TRIES = 3
"""Reachable candidates executed at most."""
MIN_BINS = 4
"""Profile bins both profiles must cover for ``fell`` to tell."""
MIN_CORRELATION = 0.3
"""The least correlation (either sign) of the profiles for ``fell`` to tell."""
TURNS = 3
"""Turn-overs of one tool at most (a tool still on its side after them is stowed as it lies)."""


def standing_higher(belief: Belief, tool: PerceivedTool) -> float:
    """How much higher (m) ``tool`` stands than lying flat (0: no pocket, or none perceived for it)."""
    flat = belief.lying.get(tool.pocket, math.inf) if tool.pocket is not None else math.inf
    return max(0.0, tool.lying_height - flat) if flat < math.inf else 0.0


def fell(belief: Belief, tool: PerceivedTool) -> float:
    """Which way ``tool`` fell on its side about its perceived x axis: +1 (its top now towards its
    -y), -1 (towards +y), 0 when its profiles do not tell. A turn ``θ`` about x puts a point's height
    ``z`` (on the tool's centre line) at ``-z sin θ`` across it: its profile across it
    (``PerceivedTool.profile(1)``) against its height profile lying flat (``Belief.lowest``). That
    profile is taken end to end when the height profile now matches it so better (a footprint
    registered the other way round along its length: the end that stood highest lying flat is the
    widest, and stands highest on its side too)."""
    lowest = belief.lowest.get(tool.pocket) if tool.pocket is not None else None
    if lowest is None:
        return 0.0
    flat = lowest.profile(2)
    heights = tool.profile(2)
    if _correlation(heights, flat[::-1]) > _correlation(heights, flat):
        flat = flat[::-1]
    correlation = _correlation(tool.profile(1), flat)
    log.info("%s: across its length against lying flat, correlation %.2f", tool.name, correlation)
    return 0.0 if abs(correlation) < MIN_CORRELATION else -math.copysign(1.0, correlation)


def _covered(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two profiles over the bins both cover, less their means (empty with fewer than ``MIN_BINS``)."""
    both = ~np.isnan(a) & ~np.isnan(b)
    if both.sum() < MIN_BINS:
        return np.zeros(0), np.zeros(0)
    return a[both] - a[both].mean(), b[both] - b[both].mean()


def _correlation(a: np.ndarray, b: np.ndarray) -> float:
    """The correlation of two profiles (0 where they share too few bins)."""
    x, y = _covered(a, b)
    return float(x @ y) / max(float(np.linalg.norm(x) * np.linalg.norm(y)), 1e-12)


def turned(gripper: Pose, yaw: float, angle: float, height: float) -> Pose:
    """``gripper`` turned ``angle`` (rad) about the horizontal axis at ``yaw`` through its own
    position, that position raised to ``height``."""
    axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    rotation = Rotation.from_rotvec(angle * axis).as_matrix() @ gripper.rotation_matrix
    return Pose.from_rotation(rotation, (gripper.position[0], gripper.position[1], height))


def _reachable(candidates: Sequence[PandaGrasp], panda: Panda, lift_height: float, yaw: float,
               turns: Sequence[float]) -> Iterator[tuple[PandaGrasp, Pose]]:
    """The candidates the arm reaches, lifted and turned by one of ``turns`` (rad, about the tool's
    x; the first it reaches), with the gripper pose of their release, best first."""
    for candidate in candidates:
        for angle in turns:
            def release(gripper: Pose, angle: float = angle) -> list[Pose]:
                return [turned(gripper, yaw, angle, TURN_HEIGHT)]

            grasp = reachable(panda, candidate, lift_height, release)
            if grasp is not None:
                yield grasp, release(grasp.pose)[0]
                break


def turn_over(context: TidyContext, tool: PerceivedTool) -> Gen[str]:
    """Turn ``tool`` over (see the module docstring); what was done, for the outcome's message."""
    world = context.world
    try:
        choice = panda_grasps(tool.perceived, "stability", int(context.rng.integers(2**31)), context.tidy.approach)
    except PerceptionError as exc:
        return f"no grasp to turn it over with ({exc})"
    way = fell(context.belief, tool)
    failures: list[str] = []
    turns = _reachable(choice.grasps, world.panda, context.tidy.lift, tool.placement.yaw,
                       (-way * TURN,) if way else (TURN, -TURN))
    for grasp, release in islice(turns, TRIES):
        why = yield from attempt(context, tool.name, grasp)
        if why is not None:
            failures.append(why)
            continue
        stopped = yield from lift(context, context.tidy.lift)
        if stopped is None and world.held() is not None:
            try:
                yield from joint_move(context, release)
            except SimulationError as exc:
                stopped = f"cannot turn it ({exc})"
        if world.held() is not None:
            world.release()
        yield from open_fingers(context, grasp.opening)
        yield from wait(context, LANDING)
        gripper = commanded_pose(context)
        yield from line_move(context, gripper.shifted(-BACK_OUT * gripper.axis(2)), free_limits(context))
        log.info("%s turned over (grasp %d, score %.3f)%s", tool.name, grasp.rank, grasp.score,
                 f", let go early: {stopped}" if stopped else "")
        return f"turned it over{f', let go early: {stopped}' if stopped else ''}"
    return f"could not turn it over ({len(choice.grasps)} candidates; {'; '.join(failures) or 'none reachable'})"
