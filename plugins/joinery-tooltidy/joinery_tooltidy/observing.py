"""The executive's observer of Tool Tidy: the fine state from the belief and the robot's own senses.

Tools enter only as the belief holds them (perceived, never the simulation's poses). What
the robot senses of itself is read from the cell: the gripper's measured pose (the robot is
at the fine location whose gripper pose, as now believed, is nearest) and whether its fingers
hold the tool the belief says they hold. A tool the fingers lost (a drop, a slip) makes the
belief forget the workbench: the next plan perceives it again.

``mismatches`` compares what a plan expects with what is observed, about the robot, the
views and the tools the plan knew; tools first seen by this observation are new knowledge,
not a failure (the plan that perceived them could not name them).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable

import numpy as np

from joinery.domains.robot.fluents import in_hand_f, loc_f
from joinery.planners.pipeline import Start
from joinery.planners.result import Fluent, State

from .perception.belief import HANDED, STOWED
from .planning.fluents import grasped_for, handed, seen, stowed, uncertain
from .planning.model import HOME, ROBOT, TidyModel
from .planning.task import TidyPlanning
from .skills.context import TidyContext

log = logging.getLogger(__name__)

NEAR = 0.15
"""How far (m) the gripper may be from where its last move ended for the robot to be still there."""


def sense_hand(context: TidyContext) -> str | None:
    """Check the fingers hold what the belief says; a lost tool makes the belief forget the
    workbench. Returns what was lost (None: nothing)."""
    belief, world = context.belief, context.world
    if belief.held is None or world.held() is not None:  # the fingers hold something
        return None
    lost = belief.held.tool
    belief.held = None
    belief.forget_workbench(f"{lost} is no longer in the hand")
    return lost


def robot_location(context: TidyContext, model: TidyModel) -> str:
    """Where the robot is: the location its last move ended at while the gripper is within
    ``NEAR`` of it (a pick-up or a look leaves it there), else the fine location nearest the
    measured gripper (gripper poses as now believed) if within ``NEAR``, else ``home``: a plan
    from there starts by moving (every move goes to its goal from wherever the arm is), so no
    look or grasp is planned where the arm is not. With a tool in hand the robot is never in
    another pocket than the tool's own (a state the planner rightly rejects: two tools in one pocket)."""
    here = context.world.gripper_pose().position
    held = context.belief.held
    own = model.own_pocket.get(held.tool) if held is not None else None
    others = {model.target(p.name) for p in model.pockets if p.name != own} if held is not None else set()
    names = [n for n in model.locations if n not in others]
    last = context.belief.at
    if last in names and float(np.linalg.norm(context.location_pose(last, model).position - here)) <= NEAR:
        return last
    distances = [float(np.linalg.norm(context.location_pose(n, model).position - here)) for n in names]
    nearest = int(np.argmin(distances))
    return names[nearest] if distances[nearest] <= NEAR else HOME


def observe(context: TidyContext) -> Start:
    """The fine state as observed, and its coarse projection."""
    sense_hand(context)
    belief = context.belief
    model = context.model()
    here = robot_location(context, model)
    state: set[Fluent] = {loc_f(ROBOT, here)} | {seen(v) for v in belief.view_names}
    held = belief.held.tool if belief.held is not None else None
    for tool in model.on_bench:
        if tool.name == held:
            assert belief.held is not None
            state |= {in_hand_f(ROBOT, tool.name), grasped_for(tool.name, belief.held.purpose), loc_f(tool.name, here)}
        else:
            state.add(loc_f(tool.name, model.at(tool.name)))
        if tool.uncertain:
            state.add(uncertain(tool.name))
    for tool in model.tools:
        if tool.done == STOWED and tool.name in model.own_pocket:
            state |= {stowed(tool.name), loc_f(tool.name, model.target(model.own_pocket[tool.name]))}
        elif tool.done == HANDED:
            state |= {handed(tool.name), loc_f(tool.name, "handover")}
    fine = frozenset(state)
    return Start(TidyPlanning(model).fine_system.project(fine), fine)


def _things(state: Iterable[Fluent]) -> set[str]:
    return {a for f in state for a in f[1:] if isinstance(a, str)}


def mismatches(expected: State, observed: State) -> list[str]:
    """Why ``observed`` is off plan: fluents about what the plan knew, expected but missing or
    present but unexpected (tools only the observation names are ignored)."""
    known = _things(expected) | {ROBOT}
    missing = sorted(str(f) for f in expected - observed)
    extra = sorted(str(f) for f in observed - expected if _things([f]) <= known)
    out = [f"expected {f}, not observed" for f in missing]
    out += [f"observed {f}, not expected" for f in extra]
    return out
