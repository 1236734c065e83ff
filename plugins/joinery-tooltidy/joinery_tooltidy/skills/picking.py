"""The look-ahead pick-up: ``pick_up_for_f(R, T, U)`` grasps tool T as purpose U (``stow`` or
``handover``) needs it (thesis Algorithm 1 in the loop).

The grasp is planned on the belief only: tool T as perceived (``PerceivedTool.perceived``)
and the grasp task of the purpose (``TidyContext.grasp_task``: ``stability`` for a stow,
``handover`` for a handover, ``baseline`` in baseline runs), with the Panda hand
(``grasps.panda_grasps``). Candidates are tried best first; one the arm cannot reach is
skipped (``grasps.reachable``: pregrasp, grasp and lifted poses, and for a stow the poses over
the tool's pocket the grasp will carry it to: the look-ahead reaches past the pick-up), at most
``TRIES`` are executed:

1. open the fingers to the grasp's approach gap, joint motion to the pregrasp
   (``TidySkillSettings.approach`` back along the gripper's axis), a line in;
2. close the fingers (the world attaches whatever tool both fingers touch);
3. fingers that missed open again and the gripper backs out to the pregrasp: the next candidate;
4. a grasped tool is lifted ``TidySkillSettings.lift`` straight up (the last of it by a joint
   motion where the line meets the arm's limits), then the hand is
   checked: it holds T and its fingers are not shut.

When no candidate works (none reachable, every try missed) the belief forgets the workbench:
the next plan perceives the tool again (a try may have nudged it) before picking it up. A tool
believed at its own pocket (a failed stow's look saw it beside it) is looked for in the pocket
instead (``looking.look_for``): seen stowed there, it is done; seen elsewhere, it is there.
The candidates near a grasp that did not serve the purpose before (``Belief.rejected``: it
covered the handle, or could not bring the tool to its release pose) are tried last, farthest first.

On success the belief records the grasp in hand (``HeldGrasp``: the gripper in the tool's
perceived frame, ``PerceivedTool.frame``). The outcome's data: the grasp task, score,
rank among the plan's candidates, tries, planning seconds and the finger contacts (per
finger, (n, 3) lists in the tool's perceived frame, m) for the task-suitability figure.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from joinery.errors import PerceptionError
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.sim.panda import FINGERS

from ..cell.world import ROBOT
from ..perception.belief import STOWED, HeldGrasp
from ..planning.model import APPROACH, HOVER
from . import looking, turning
from .context import TidyContext
from .grasps import PandaGrasp, panda_grasps, reachable
from .handling import attempt, lift
from .moving import DOMAINS

log = logging.getLogger(__name__)

TRIES = 3
"""Reachable candidates executed at most before the pick-up fails."""
SHUT = 0.001
"""A finger gap below this (m) holds nothing."""
CONTACT = 0.002
"""Finger surface this close (m) to the tool counts as touching it."""
COVERING = 0.03
"""A candidate this close (m) to a rejected grasp is near it (tried last)."""


def finger_contacts(context: TidyContext, tool: str, frame: Pose) -> list[np.ndarray]:
    """Where each finger touches ``tool`` now: per finger, points (n, 3) in ``frame`` (m)."""
    physics = context.world.physics
    out = []
    for finger in FINGERS:
        points = [p.position_on_b for p in physics.closest(ROBOT, tool, CONTACT, link_a=finger)]
        out.append(frame.inverse().transform(np.array(points).reshape(-1, 3)))
    return out


def _avoiding(candidates: Sequence[PandaGrasp], frame: Pose, rejected: list[Pose]) -> tuple[list[PandaGrasp], int]:
    """The candidates in the order to try them: those farther than ``COVERING`` from every grasp in
    ``rejected`` (the gripper in the tool's ``frame``) best first, then the others farthest first (so
    a tool whose every candidate was near a rejected grasp is still grasped, as differently as it can
    be); and how many were near one."""
    if not rejected:
        return list(candidates), 0
    to_tool = frame.inverse()
    distance = [min(float(np.linalg.norm((to_tool @ c.pose).position - g.position)) for g in rejected)
                for c in candidates]
    clear = [c for c, d in zip(candidates, distance, strict=True) if d > COVERING]
    near = sorted((i for i, d in enumerate(distance) if d <= COVERING), key=lambda i: -distance[i])  # stable
    return clear + [candidates[i] for i in near], len(near)


def _release_poses(context: TidyContext, pocket_name: str, frame: Pose) -> Callable[[Pose], list[Pose]]:
    """For a stow into ``pocket_name``: the gripper poses at the pocket's ``above``, ``approach`` and
    release heights that a grasp (a gripper pose, the tool perceived at ``frame``) brings the tool to."""
    pocket = context.pocket(pocket_name)
    targets = [context.tool_target(pocket, height) for height in (HOVER, APPROACH, 0.0)]
    return lambda gripper: [target @ frame.inverse() @ gripper for target in targets]


@dataclass(frozen=True)
class PickUpForF:
    """``pick_up_for_f(R, T, U)``: grasp tool T with the grasp purpose U asks for, and lift it."""

    name: str = "pick_up_for_f"
    domains: tuple[str, ...] = DOMAINS

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, tool, purpose = call.unpack("robot", "tool", "purpose")
        world, belief = context.world, context.belief
        if tool not in belief.tools:
            return SkillOutcome(False, f"{call}: {tool} is not a perceived tool (perceived: "
                                       f"{', '.join(belief.tools) or 'none'})")
        if world.held() is not None:
            return SkillOutcome(False, f"{call}: the hand already holds something")
        perceived = belief.tools[tool]
        higher = turning.standing_higher(belief, perceived)
        if purpose == "stow" and higher > turning.ON_ITS_SIDE and belief.turns.get(tool, 0) < turning.TURNS:
            belief.turns[tool] = belief.turns.get(tool, 0) + 1
            done = yield from turning.turn_over(context, perceived)
            belief.forget_workbench(f"{tool} was turned over")
            return SkillOutcome(False, f"{call}: {tool} stands {higher * 1000:.1f} mm higher than lying flat, on "
                                       f"its side: {done}", {"turned_over": True})
        task = context.grasp_task(purpose)
        try:
            choice = panda_grasps(perceived.perceived, task, int(context.rng.integers(2**31)), context.tidy.approach)
        except PerceptionError as exc:
            return SkillOutcome(False, f"{call}: no grasp planned ({exc})")
        frame = perceived.frame
        data: dict[str, Any] = {"task": task, "candidates": len(choice.grasps), "planning_seconds": choice.seconds}
        failures: list[str] = []
        unreachable = 0
        start = world.time
        order, avoided = _avoiding(choice.grasps, frame, belief.rejected.get((tool, purpose), []))
        then = _release_poses(context, perceived.pocket, frame) if purpose == "stow" and perceived.pocket else None
        for candidate in order:
            if len(failures) >= TRIES:
                break
            grasp = reachable(world.panda, candidate, context.tidy.lift, then)
            if grasp is None:
                unreachable += 1
                continue
            why = yield from attempt(context, tool, grasp)
            if why is not None:
                log.info("%s: candidate %d (score %.3f) failed: %s", call, grasp.rank, grasp.score, why)
                failures.append(why)
                continue
            gripper = world.gripper_pose()
            held = world.held()
            assert held is not None
            contacts = finger_contacts(context, held, frame)
            lifted = yield from lift(context, context.tidy.lift)
            gap = world.panda.finger_width()
            data |= {"score": grasp.score, "rank": grasp.rank, "tries": len(failures) + 1, "finger_gap": gap,
                     "near_rejected": avoided, "planned_in_tool": (frame.inverse() @ candidate.pose).position.tolist(),
                     "contacts": [c.round(5).tolist() for c in contacts], "seconds": world.time - start}
            if world.held() is None or gap < SHUT:
                return SkillOutcome(False, f"{call}: {tool} was lost while lifting (gap {gap * 1000:.1f} mm)", data)
            if lifted is not None:
                return SkillOutcome(False, f"{call}: holding {tool}, the lift stopped: {lifted}", data)
            belief.held = HeldGrasp(tool, purpose, task, frame.inverse() @ gripper)
            return SkillOutcome(True, f"holding {tool} for {purpose} ({task} grasp {grasp.rank}, score "
                                      f"{grasp.score:.3f}, try {len(failures) + 1}, fingers at {gap * 1000:.1f} mm)",
                                data)
        pocket = looking.pocket_around(context, perceived)
        if pocket is not None:  # seen beside its pocket after a stow; the tries found nothing to hold: look again
            look = yield from looking.look_for(context, tool, pocket)
            if looking.seen_stowed(look):
                belief.finish(tool, STOWED)
                return SkillOutcome(False, f"{call}: nothing to hold; {tool} is seen stowed in {pocket.name} "
                                           f"({look.horizontal * 1000:.1f} mm, {math.degrees(look.yaw):.1f} deg)", data)
            belief.lost_at_pocket(tool, look.placement)
        else:  # no grasp worked on this perception of the tool (a try may have nudged it): perceive it again
            belief.forget_workbench(f"no grasp of {tool} worked")
        if not choice.grasps:
            return SkillOutcome(False, f"{call}: none of the {choice.found} {task} grasps synthesis found "
                                       "approaches from above", data)
        tried = f": {'; '.join(failures)}" if failures else ""
        return SkillOutcome(False, f"{call}: no grasp of {len(choice.grasps)} {task} candidates worked "
                                   f"({avoided} near a rejected grasp, {unreachable} out of reach, "
                                   f"{len(failures)} tried{tried})", data)
