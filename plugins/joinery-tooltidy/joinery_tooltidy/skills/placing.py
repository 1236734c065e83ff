"""Letting go of a held tool: ``stow_f(R, T, Q)`` into its pocket, ``hand_over_f(R, T)`` to the person.

Both skills yield once per control period and judge their outcome by their own check,
never by the plan: a stow by a look into the pocket after the hand has retreated
(``looking.look_into_pocket``), a handover by the person's grip (the simulated person
takes a tool by a free part of its handle and holds it). On success the belief records
the tool as done (``belief.STOWED``/``belief.HANDED``).

Frames and units: world frame, metres, radians; a tool's pose is its object frame's.
The person's side of a handover reads the ground truth (the true instance's handle
region, where the robot's fingers touch it): the person is part of the simulated world.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from joinery.errors import SimulationError
from joinery.perception.grasping.regions import region_mask
from joinery.perception.objects import make_instance
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import Gen, commanded_pose, free_limits, line_move, open_fingers, wait
from joinery.skills.sim.panda import FINGERS

from ..cell import person as _person
from ..cell.world import BOARD, ROBOT, tilt_of
from ..perception import belief as _belief
from ..planning.model import APPROACH
from ..scene import Pocket
from . import looking
from .context import TidyContext
from .moving import carry

log = logging.getLogger(__name__)

T = TypeVar("T")

DOMAINS = ("tooltidy",)
LEVEL = math.radians(5.0)
"""Largest tilt (rad) of the held tool, as believed, at which ``stow_f`` lets it drop into its pocket."""
AT_POCKET = 0.005
"""Largest distance (m) of the believed tool frame from its release pose for ``stow_f`` to start."""
OPENING = 0.012
"""How much wider (m) than the held tool the fingers open to let go of it."""
HANDLE_TASK = "tool_use"
"""The grasp-region task whose region is a tool's handle (``perception/grasping/tasks.yaml``)."""
FINGER_CLEARANCE = 0.03
"""Handle points nearer than this (m) to where the robot's fingers touch the tool are not free for the person."""
FINGER_HALF_WIDTH = 0.010
"""Half the width (m) of a Panda finger pad, along the gripper's x."""
TOUCHING = 0.002
"""A finger this close (m) to the tool touches it."""
PERSON_TIMEOUT = 1.0
"""Longest (simulated s) the person's hand may take to close on a presented tool."""
HANDLE_SHARE = 0.8
"""Least fraction of the person's held points on the handle for a handover to count."""
NEIGHBOURS = 0.15
"""After a stow, the stowed tools in pockets this close (m, between rest poses) are looked at again."""
BLOCKED = 0.03
"""A held tool that the arm brings no nearer than this (m) to its release pose (the walls hold it off)
is let go there, and the look into the pocket judges it; one farther off is put back."""
PUT_BACK = 0.005
"""Height (m) above its grasp on the workbench at which a tool is let go when put back."""


def _watched(steps: Gen[T], watch: Callable[[], None]) -> Gen[T]:
    """Run ``steps``, calling ``watch`` after every control period."""
    try:
        while True:
            next(steps)
            yield
            watch()
    except StopIteration as stop:
        return stop.value


def _not_holding(context: TidyContext, tool: str, doing: str) -> SkillOutcome | None:
    held = context.belief.held
    if held is None or held.tool != tool or context.world.held() is None:
        holding = held.tool if held is not None else "nothing"
        return SkillOutcome(False, f"cannot {doing} {tool}: holding {holding}"
                                   f"{'' if context.world.held() else ' (the fingers are empty)'}")
    return None


def _believed_tool(context: TidyContext) -> Pose:
    """The held tool's frame as believed: where the grasp in hand puts it from the gripper's pose."""
    held = context.belief.held
    assert held is not None
    return context.world.gripper_pose() @ held.gripper_in_tool.inverse()


def _retreat(context: TidyContext, distance: float) -> Gen[None]:
    """Back the open hand out along its own axis by ``distance`` (m)."""
    here = commanded_pose(context)
    yield from line_move(context, here.shifted(-distance * here.axis(2)), free_limits(context))


@dataclass(frozen=True)
class StowF:
    """``stow_f(R, T, Q)``: at ``in_Q`` with T in hand, let T drop into pocket Q and check by looking.

    Refused (nothing released) when T is not in hand. A tool not at its release pose, or whose
    believed frame is tilted beyond ``LEVEL``, is moved there first (over the pocket, then down,
    level: a plan that had the arm at ``in_Q`` while it was elsewhere); still tilted, it is put back
    where it was picked up and the grasp rejected (``_put_back``); still within ``BLOCKED`` of it
    (a tool that sits in the fingers otherwise than believed meets the walls), it is let go
    there and the look judges it; farther, it is put back where it was picked up and the grasp
    rejected (``_put_back``), so the next pick-up grasps it another way. Otherwise the fingers open, T settles
    (``TidySkillSettings.settle_time``), the hand backs out along its axis to the approach
    height and the wrist camera looks into the pocket: stowed when what it sees passes the one rule
    (``looking.seen_stowed``, ``stowing.stowed``). Outcome
    data: ``touched_board`` (the Panda touched the board while stowing), ``tilt`` (T's true
    tilt in hand at release, rad), and the look's ``horizontal`` (m), ``yaw`` (rad) and
    ``standing`` (m) errors, and ``knocked``: the neighbouring stowed tools a look after the
    stow no longer saw stowed (taken back from the done tools, so the plan stows them again);
    after the task's last stow (``last_look``) every stowed pocket is looked into so.
    """

    name: str = "stow_f"
    domains: tuple[str, ...] = DOMAINS

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, tool, pocket_name = call.unpack("robot", "tool", "pocket")
        refused = _not_holding(context, tool, "stow")
        if refused is not None:
            return refused
        world, held = context.world, context.belief.held
        started, simulated = time.perf_counter(), world.time
        assert held is not None
        pocket = context.pocket(pocket_name)
        release = context.tool_target(pocket, 0.0).position
        believed = _believed_tool(context)
        off = float(np.linalg.norm(believed.position - release))
        if off > AT_POCKET or tilt_of(believed) > LEVEL:  # not as the plan has it (a move that ended short or
            # tilted): over the pocket, then down, level
            log.info("stow_f %s: %.1f mm from its release pose over %s, tilted %.1f deg; moving there first", tool,
                     off * 1000, pocket_name, math.degrees(tilt_of(believed)))
            for height in (APPROACH, 0.0):
                yield from line_move(context, context.tool_target(pocket, height) @ held.gripper_in_tool,
                                     free_limits(context))
            believed = _believed_tool(context)
            off = float(np.linalg.norm(believed.position - release))
        if AT_POCKET < off <= BLOCKED:  # held off by the walls (a tool off in hand): let go, the look judges it
            log.info("stow_f %s: held %.1f mm from its release pose over %s; letting go there", tool, off * 1000,
                     pocket_name)
        elif off > AT_POCKET:
            where = f"it is believed {off * 1000:.1f} mm from its release pose over {pocket_name}"
            put = yield from _put_back(context, tool, f"the grasp could not bring it to its release pose ({where})")
            return SkillOutcome(False, f"cannot stow {tool}: {where}; {put}")
        if tilt_of(believed) > LEVEL:
            where = (f"it is tilted {math.degrees(tilt_of(believed)):.1f} deg in hand "
                     f"(at most {math.degrees(LEVEL):.0f})")
            put = yield from _put_back(context, tool, f"the grasp could not bring it level ({where})")
            return SkillOutcome(False, f"cannot stow {tool}: {where}; {put}")
        touched = [bool(world.physics.contacts(ROBOT, BOARD))]

        def watch() -> None:
            touched[0] = touched[0] or bool(world.physics.contacts(ROBOT, BOARD))

        true = world.held()
        assert true is not None
        tilt = tilt_of(world.pose(true))
        world.release()
        context.belief.held = None
        width = world.panda.finger_width()
        yield from _watched(open_fingers(context, width + OPENING), watch)
        yield from _watched(wait(context, context.tidy.settle_time), watch)
        approach = context.tool_target(pocket, APPROACH) @ held.gripper_in_tool
        rise = float(approach.position[2] - commanded_pose(context).position[2])
        yield from _watched(_retreat(context, rise / max(-commanded_pose(context).axis(2)[2], 1e-3)), watch)
        look = yield from _watched(looking.look_for(context, tool, pocket), watch)
        data: dict[str, Any] = {"touched_board": touched[0], "tilt": tilt, "horizontal": look.horizontal,
                                "yaw": look.yaw, "standing": look.standing}
        seen, ok = look.placement is not None, looking.seen_stowed(look)
        log.info("stow_f %s into %s: %s, %.1f mm / %.1f deg off, tilt %.1f deg, board %s; %.2f s simulated, "
                 "%.2f s wall", tool, pocket_name, "stowed" if ok else "not stowed", look.horizontal * 1000,
                 math.degrees(look.yaw), math.degrees(tilt), "touched" if touched[0] else "clear",
                 world.time - simulated, time.perf_counter() - started)
        if not ok:
            seen_as = (f"seen {look.horizontal * 1000:.1f} mm and {math.degrees(look.yaw):.1f} deg from its pose, "
                       f"standing {look.standing * 1000:.1f} mm high" if seen else "not seen")
            context.belief.lost_at_pocket(tool, look.placement)
            return SkillOutcome(False, f"{tool} is not stowed in {pocket_name}: {seen_as}", data)
        context.belief.finish(tool, _belief.STOWED)
        last = _every_stow_done(context)
        knocked = yield from _check_stowed(context, pocket, everywhere=last)
        data |= {"knocked": knocked, "last_look": last}
        also = f"; knocked out of their pockets: {', '.join(knocked)}" if knocked else ""
        return SkillOutcome(True, f"{tool} stowed in {pocket_name} ({look.horizontal * 1000:.1f} mm, "
                                  f"{math.degrees(look.yaw):.1f} deg){also}", data)


def _every_stow_done(context: TidyContext) -> bool:
    """Whether the belief has every stow the task asks for done (the stow just ended was the last)."""
    belief = context.belief
    stowed = Counter(belief.finished[name].object_class for name in belief.stowed_pockets())
    return not Counter(context.world.settings.stow) - stowed


def _check_stowed(context: TidyContext, pocket: Pocket, everywhere: bool) -> Gen[list[str]]:
    """Look into the pockets within ``NEIGHBOURS`` of ``pocket`` whose tools are stowed (a tool
    carried in may have knocked them), or, ``everywhere`` (after the task's last stow: the last look
    before its goal counts as reached), into every such pocket; each not seen stowed any more is
    taken back from the done tools (``Belief.reopen``, ``Belief.lost_at_pocket``), so the plan stows
    it again. The arm ends over ``pocket`` again, where the plan has it. The tools knocked out, by name."""
    belief, knocked, looked = context.belief, [], False
    for name, pocket_name in belief.stowed_pockets().items():
        if pocket_name == pocket.name:
            continue
        neighbour = context.pocket(pocket_name)
        if not everywhere and math.hypot(neighbour.rest.x - pocket.rest.x,
                                         neighbour.rest.y - pocket.rest.y) > NEIGHBOURS:
            continue
        look = yield from looking.look_for(context, name, neighbour)
        looked = True
        if looking.seen_stowed(look):
            continue
        log.info("stow_f: %s is no longer stowed in %s (seen %.1f mm, %.1f deg, standing %.1f mm)", name,
                 neighbour.name, look.horizontal * 1000, math.degrees(look.yaw), look.standing * 1000)
        belief.reopen(name)
        belief.lost_at_pocket(name, look.placement)
        knocked.append(name)
    if looked:
        yield from looking.over_pocket(context, pocket)
    return knocked


def _free_handle(context: TidyContext, tool: str, handle: np.ndarray) -> np.ndarray:
    """The handle points (object frame, (N, 3) m) farther than ``FINGER_CLEARANCE`` from the robot's
    finger pads, each pad the segment across its finger's width (the gripper's x) through
    where it touches the tool."""
    world = context.world
    gripper = world.gripper_pose()
    touches = np.array([c.position_on_b for finger in FINGERS
                        for c in world.physics.closest(ROBOT, tool, TOUCHING, link_a=finger)]).reshape(-1, 3)
    local = (gripper.inverse() @ world.pose(tool)).transform(handle)
    offsets = local[:, None, :] - gripper.inverse().transform(touches)[None, :, :]
    offsets[..., 0] = np.maximum(np.abs(offsets[..., 0]) - FINGER_HALF_WIDTH, 0.0)
    return handle[np.linalg.norm(offsets, axis=2).min(axis=1, initial=np.inf) > FINGER_CLEARANCE]


def _put_back(context: TidyContext, tool: str, why: str) -> Gen[str]:
    """Put the held ``tool`` back where it was picked up (its grasp there, ``PUT_BACK`` higher),
    let go and back out; the belief rejects the grasp (``Belief.reject``) so the next pick-up for
    the purpose grasps it another way. ``why``: the grasp's failing, for the log. What was done, in words."""
    world, belief = context.world, context.belief
    held, perceived = belief.held, belief.tools.get(tool)
    assert held is not None
    if perceived is None:
        return "kept in hand: where it was picked up is not known"
    down = perceived.frame @ held.gripper_in_tool
    try:
        yield from carry(context, down.shifted(np.array([0.0, 0.0, context.tidy.lift])))
        yield from line_move(context, down.shifted(np.array([0.0, 0.0, PUT_BACK])), free_limits(context))
    except SimulationError as exc:
        return f"kept in hand: where it was picked up is out of reach ({exc})"
    world.release()
    belief.reject(held)
    yield from open_fingers(context, world.panda.finger_width() + OPENING)
    yield from _retreat(context, context.tidy.approach)
    log.info("%s: %s; put back where it was picked up", tool, why)
    return "put back where it was picked up, to be grasped another way"


@dataclass(frozen=True)
class HandOverF:
    """``hand_over_f(R, T)``: at ``handover`` with T in hand, give T to the person.

    The person takes T by a free part of its handle (the ``HANDLE_TASK`` region of the true
    instance, less what lies within ``FINGER_CLEARANCE`` of the robot's finger pads): when no
    free stretch is ``person.ROOM`` long, T is put back where it was picked up (``_put_back``)
    and the skill fails, so the plan picks it up again with another grasp. The person's hand goes around the longest
    (``person.free_stretch``, ``person.grip_pose``) and closes; once it holds T the robot lets go and backs out.
    Handed over when the person holds T with at least ``HANDLE_SHARE`` of the held points
    on the handle. Outcome data: ``handle_fraction`` (of the person's held points).
    """

    name: str = "hand_over_f"
    domains: tuple[str, ...] = DOMAINS

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, tool = call.unpack("robot", "tool")
        refused = _not_holding(context, tool, "hand over")
        if refused is not None:
            return refused
        world = context.world
        started, simulated = time.perf_counter(), world.time
        true = world.held()
        assert true is not None
        scene_tool = world.tools[true]
        instance = make_instance(scene_tool.object_class, scene_tool.instance)
        vertices = instance.mesh.vertices
        handle = vertices[region_mask(instance, HANDLE_TASK, vertices)]
        free = _free_handle(context, true, handle)
        stretch = _person.free_stretch(handle, free) if len(free) else None
        if stretch is None or stretch.length < _person.ROOM:
            put = yield from _put_back(context, tool, "the grasp covered the handle")
            return SkillOutcome(False, f"cannot hand over {tool}: the handle is covered by the robot's fingers; {put}",
                                {"handle_fraction": 0.0})
        hand = world.person
        hand.move_to(_person.grip_pose(world.pose(true), stretch, world.gripper_pose().axis(2)))
        hand.close()
        for _ in range(max(1, round(PERSON_TIMEOUT / context.dt))):
            yield
            holding = world.person_holds()
            if holding is not None and holding.tool == true:
                break
        else:
            hand.open()
            return SkillOutcome(False, f"the person did not take {tool} within {PERSON_TIMEOUT:.1f} s",
                                {"handle_fraction": 0.0})
        world.release()
        context.belief.held = None
        yield from open_fingers(context, world.panda.finger_width() + OPENING)
        yield from _retreat(context, context.tidy.approach)
        hold = world.person_holds()
        if hold is None or hold.tool != true:
            return SkillOutcome(False, f"the person dropped {tool}", {"handle_fraction": 0.0})
        fraction = float(region_mask(instance, HANDLE_TASK, hold.points).mean()) if len(hold.points) else 0.0
        data = {"handle_fraction": fraction}
        world.person_puts_away(true, fraction)
        log.info("hand_over_f %s: the person holds it, %.0f %% of %d held points on the handle; %.2f s simulated, "
                 "%.2f s wall", tool, 100 * fraction, len(hold.points), world.time - simulated,
                 time.perf_counter() - started)
        if fraction < HANDLE_SHARE:
            context.belief.tools.pop(tool, None)
            context.belief.forget_workbench(f"the person took {tool} away by the wrong part")
            return SkillOutcome(False, f"the person holds {tool} off its handle ({100 * fraction:.0f} % on it)",
                                data)
        context.belief.finish(tool, _belief.HANDED)
        return SkillOutcome(True, f"{tool} handed over by its handle ({100 * fraction:.0f} % of the grip)", data)
