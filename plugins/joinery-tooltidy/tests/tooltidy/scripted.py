"""A scripted Tool Tidy cell and scripted skills for tick-by-tick tests of the executive tree.

What is scripted and why: the tests are about the executive (observe, plan, execute, the
``round`` of ``UntilGoal``, the replans of ``retry``), so the domain task is the real
``TidyCellTask``: its observer (``observing.observe``), ``mismatches``, ``needless`` and
``progress``, and the real planner (clingo). Only the cell and the skills are scripted.
The real observer reads just two senses from the cell, the gripper's pose and whether the
fingers hold something, and everything else from the belief; so ``ScriptedCell`` keeps
those two senses and its own truth (each tool's class and where it is), and the scripted
skills update the belief the way the real ones do (``look_f`` perceives after the last
view, ``identify_f`` renames through ``Belief.next_name``, a pick-up records the grasp in
hand, ``stow_f`` and ``hand_over_f`` finish the tool). Keeping the real observer in the
loop is the point: a slip seen by the fingers, a renamed tool or a stow that ends above
its pocket reach the tree as the plugin itself reports them, not as a stand-in would.

No pybullet, no perception: a perceived tool carries an empty ``PerceivedObject``. The
package comes from the ``tooltidy`` fixture (``conftest.py``), so it is passed in (``tt``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import ModuleType
from typing import Any

import numpy as np

from joinery.hookspecs import hookimpl
from joinery.perception.psdf import SurfaceCloud
from joinery.perception.scan import PerceivedObject
from joinery.se3 import Pose
from joinery.skills.api import SkillCall, SkillOutcome

PERIOD = 0.1
"""Simulated seconds per control period."""
SURE, UNSURE = 0.95, 0.6
"""Identification probabilities of a scripted look (the threshold is 0.8)."""
SLIP = 0.03
"""How far (m, along x) a tool that slipped from the fingers lies from where it was."""
FINE_ACTIONS = ("move_f", "look_f", "identify_f", "pick_up_for_f", "stow_f", "hand_over_f")


@dataclass
class TrueTool:
    """A tool as it really is: its class, where it lies (``bench``, ``hand``, ``stowed``,
    ``handed``) and its planar pose on the workbench (world frame, m, rad)."""

    name: str
    object_class: str
    placement: Any
    where: str = "bench"


class ScriptedCell:
    """The cell's truth and the robot's two senses; ``time`` advances by ``PERIOD`` per step.

    ``looks_like``: the class (and probability) a tool first appears to have, by true name
    (default: its own, sure); ``extra``: tools on the workbench the task does not name,
    ``(class, (x, y, yaw))``, perceived (so named) before the task's; ``absent``: classes of the
    task left off the workbench; ``slips``: how many pick-ups end with the tool sliding out of the fingers.
    """

    def __init__(self, tt: ModuleType, settings: Any, seed: int = 0, *, looks_like: dict[str, tuple[str, float]]
                 | None = None, extra: tuple[tuple[str, tuple[float, float, float]], ...] = (),
                 absent: tuple[str, ...] = (), slips: int = 0):
        self.settings = settings
        self.dt = PERIOD
        self.time, self.steps = 0.0, 0
        scene = tt.scene.layout(settings, seed)
        tools = [TrueTool(f"extra_{k}", c, tt.scene.Placement(*xyyaw)) for k, (c, xyyaw) in enumerate(extra, 1)]
        tools += [TrueTool(t.name, t.object_class, p) for t, p in zip(scene.tools, scene.poses, strict=True)
                  if t.object_class not in absent]
        self.tools = {t.name: t for t in tools}
        self.looks_like = dict(looks_like or {})
        self.slips = slips
        self.seen_as: dict[str, str] = {}
        """Belief name → true name (what the scripted perception matched)."""
        self.gripper = Pose.translation_only(*tt.planning.model.HOME_POSE)
        self.holding: str | None = None

    # -- the executive's World ---------------------------------------------------------
    def step(self) -> None:
        self.time = round(self.time + PERIOD, 6)
        self.steps += 1

    def capture(self, width: int, height: int) -> np.ndarray:
        return np.zeros((height, width, 3), np.uint8)

    def close(self) -> None:
        pass

    # -- what the observer senses ------------------------------------------------------
    def gripper_pose(self) -> Pose:
        return self.gripper

    def held(self) -> str | None:
        return self.holding

    # -- the truth -----------------------------------------------------------------------
    def on_bench(self) -> list[TrueTool]:
        return [t for t in self.tools.values() if t.where == "bench"]

    def where(self) -> dict[str, str]:
        return {n: t.where for n, t in self.tools.items()}


def _nothing_perceived(object_class: str) -> PerceivedObject:
    empty = np.zeros((0, 3))
    return PerceivedObject(object_class, SurfaceCloud(empty, empty, np.zeros(0)), (), empty, (), (), (), (), ())


def _move(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    location = call.args[1]
    context.world.gripper = context.location_pose(location)
    context.belief.at = location
    return SkillOutcome(True, f"reached {location}")


def _look(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    """A view from ``call``'s view location; after the last one the workbench's tools go in the belief."""
    cell, belief = context.world, context.belief
    view = call.args[1]
    if view not in belief.view_names:
        belief.view_names.append(view)
    if any(v not in belief.view_names for v in context.model().views):
        return SkillOutcome(True, f"view {view} taken")
    seen, taken = [], set()
    for tool in cell.on_bench():
        object_class, probability = cell.looks_like.get(tool.name, (tool.object_class, SURE))
        name = belief.next_name(object_class, taken)
        taken.add(name)
        cell.seen_as[name] = tool.name
        seen.append(tt.perception.belief.PerceivedTool(name, object_class, probability, probability < 0.8,
                                                       tool.placement, None, 0.0, _nothing_perceived(object_class),
                                                       np.zeros((0, 3))))
    belief.perceived(seen)
    return SkillOutcome(True, f"seen on the workbench: {', '.join(t.name for t in seen)}",
                        {"tools": [t.name for t in seen]})


def _identify(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    """The second look sees the true class: the tool is sure now, renamed when its class changed."""
    cell, belief = context.world, context.belief
    name = call.args[1]
    tool = belief.tools[name]
    truth = cell.tools[cell.seen_as[name]]
    again = replace(tool, object_class=truth.object_class, probability=SURE, uncertain=False)
    if again.object_class == tool.object_class:
        belief.tools[name] = again
        return SkillOutcome(True, f"{name} is a {again.object_class}")
    renamed = replace(again, name=belief.next_name(again.object_class, set(belief.tools) - {name}))
    del belief.tools[name]
    belief.tools[renamed.name] = renamed
    cell.seen_as[renamed.name] = cell.seen_as.pop(name)
    return SkillOutcome(True, f"{name} is a {renamed.object_class}: now {renamed.name}",
                        {"renamed": {name: renamed.name}})


def _pick_up(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    """The fingers close on the tool; with ``slips`` left it slides out as the pick-up ends
    (the skill does not notice: the observer's sense of the hand does)."""
    cell, belief = context.world, context.belief
    _robot, name, purpose = call.args
    truth = cell.tools[cell.seen_as[name]]
    belief.held = tt.perception.belief.HeldGrasp(name, purpose, context.grasp_task(purpose),
                                                 Pose.translation_only(0, 0, 0))
    if cell.slips > 0:
        cell.slips -= 1
        p = truth.placement
        truth.placement = replace(p, x=p.x + SLIP)
        return SkillOutcome(True, f"{name} picked up for {purpose}")
    truth.where, cell.holding = "hand", truth.name
    return SkillOutcome(True, f"{name} picked up for {purpose}")


def _finish(tt: ModuleType, context: Any, call: SkillCall, how: str) -> SkillOutcome:
    cell, belief = context.world, context.belief
    name = call.args[1]
    truth = cell.tools[cell.seen_as[name]]
    truth.where, cell.holding = how, None
    belief.finish(name, how)
    return SkillOutcome(True, f"{name} {how}")


def _stow(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    """The tool into its pocket; the hand ends above the pocket (``fine.lp``)."""
    outcome = _finish(tt, context, call, tt.perception.belief.STOWED)
    above = context.model().above(call.args[2])
    context.world.gripper = context.location_pose(above)
    context.belief.at = above
    return outcome


def _hand_over(tt: ModuleType, context: Any, call: SkillCall) -> SkillOutcome:
    return _finish(tt, context, call, tt.perception.belief.HANDED)


EFFECTS = {"move_f": _move, "look_f": _look, "identify_f": _identify, "pick_up_for_f": _pick_up,
           "stow_f": _stow, "hand_over_f": _hand_over}


@dataclass
class ScriptedSkill:
    """One Tool Tidy fine action: ``periods`` control periods, then its effect on the belief and
    the cell; fails (changing nothing) the first ``fail`` times."""

    tt: ModuleType
    name: str
    periods: int = 2
    fail: int = 0
    domains: tuple[str, ...] = ("tooltidy",)
    calls: list[SkillCall] = field(default_factory=list)

    def run(self, context: Any, call: SkillCall):
        self.calls.append(call)
        for _ in range(self.periods):
            yield
        if self.fail > 0:
            self.fail -= 1
            return SkillOutcome(False, "scripted failure")
        return EFFECTS[self.name](self.tt, context, call)


class ScriptedPlugin:
    """A plugin registering one scripted skill per Tool Tidy fine action (``fail``: per action name)."""

    def __init__(self, tt: ModuleType, **fail: int):
        self.skills = {n: ScriptedSkill(tt, n, fail=fail.get(n, 0)) for n in FINE_ACTIONS}

    @hookimpl
    def joinery_register_skills(self, register):
        for skill in self.skills.values():
            register(skill)
