"""The looking skills: ``look_f(R, V)`` and ``identify_f(R, T)``, and the look into a pocket that
stows and pick-ups check by (``look_for``, judged by ``seen_stowed``).

They see the cell only through the wrist camera (``sensing.capture``) and turn views into
belief with the ``perceiving.Perceiver``. The perceiver a skill uses comes from its
``perceiver`` factory (default ``default_perceiver``: the default identifier and keypoint
networks, which ``prepare_models`` loads, or trains and stores, before the run starts:
``TidyCellTask.prepare``).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

from joinery.errors import PerceptionError, SkillError
from joinery.perception import identification
from joinery.perception.keypoints import training
from joinery.perception.keypoints.model import TrainSettings, model_path
from joinery.perception.render import View
from joinery.skills.api import SkillCall, SkillOutcome, SkillRun
from joinery.skills.arm import Gen, move_to, settle, wait

from ..cell.stowing import stowed
from ..perception.belief import STOWED, PerceivedTool
from ..perception.perceiving import Perceiver, PocketLook
from ..perception.sensing import capture
from ..planning.model import view_positions
from ..scene import Pocket
from .context import TidyContext, looking_down

log = logging.getLogger(__name__)

DOMAINS = ("tooltidy",)
BESIDE_POCKET = 0.05
"""A tool believed this close (m) to its pocket's rest pose is at its pocket: a look into the pocket
judges whether it is stowed after all (a pick-up that found nothing to hold, a look over the board)."""
STILL = 0.1
"""Simulated seconds the camera is held still after the arm settled, before a view is taken."""


IDENTIFIER_MINUTES = 2.5
"""Roughly how long (minutes, two cores) training the default identifier takes (148 s measured)."""
KEYPOINTS_MINUTES = 10.0
"""Roughly how long (minutes, two cores) training one class's default keypoint network takes (a new
user's first mixed_5 run trained the identifier and two classes in over 20 minutes)."""
IDENTIFIER = "tool identifier"
IDENTIFIER_SETTINGS = identification.IdentifierSettings()
"""The default identifier's training settings."""
KEYPOINT_SETTINGS = TrainSettings()
"""The default keypoint networks' training settings."""

_MODELS: dict[str, Any] = {}
"""The default models prepared in this process (``prepare_models``) by name: ``IDENTIFIER`` and each
class's keypoint network (``_keypoints``)."""


def _keypoints(object_class: str) -> str:
    return f"{object_class} keypoint network"


def _made(name: str, path: Path, minutes: float, make: Callable[[], Any], progress: Callable[[str], None]) -> None:
    """Load or train the model ``name`` (stored at ``path``); a line to ``progress`` before and after a training."""
    if name in _MODELS:
        return
    if path.is_file():
        _MODELS[name] = make()
        log.info("loaded the %s from %s", name, path)
        return
    progress(f"preparing: training the {name} (roughly {minutes:g} min on two cores; stored as {path})")
    started = time.perf_counter()
    _MODELS[name] = make()
    progress(f"preparing: the {name} trained in {time.perf_counter() - started:.0f} s")


def prepare_models(handover: Iterable[str], progress: Callable[[str], None] = lambda text: None) -> None:
    """Load, or train and store, the default models a task's perceiver needs: the identifier and
    the keypoint networks of the classes it hands over; each one trained is reported to ``progress``."""
    _made(IDENTIFIER, identification.model_path(IDENTIFIER_SETTINGS, 0), IDENTIFIER_MINUTES,
          lambda: identification.load_or_train(IDENTIFIER_SETTINGS), progress)
    for object_class in sorted(set(handover)):
        _made(_keypoints(object_class), model_path(object_class, KEYPOINT_SETTINGS, 0), KEYPOINTS_MINUTES,
              partial(training.load_or_train, object_class, KEYPOINT_SETTINGS), progress)


def _prepared(name: str) -> Any:
    """A model ``prepare_models`` made; a skill never trains one inside a tick (``SkillError``)."""
    try:
        return _MODELS[name]
    except KeyError:
        raise SkillError(f"the {name} is not prepared: the task's prepare() loads or trains it before the "
                         "run starts, never a skill inside a tick") from None


def default_perceiver(context: TidyContext) -> Perceiver:
    """The task's perceiver with the default models ``prepare_models`` made.

    Keypoints are triangulated for the classes the task hands over: the handover grasp's task
    model needs them; a stow's grasp (the centre preference) and the baseline need the surface only.
    """
    settings = context.world.settings
    return Perceiver(settings, context.pockets, _prepared(IDENTIFIER), lambda c: _prepared(_keypoints(c)),
                     context.tidy.identify_threshold, frozenset(settings.handover))


PerceiverFactory = Callable[[TidyContext], Perceiver]


def _look(context: TidyContext) -> Gen[View]:
    """Let the arm come to rest, then take one view with the wrist camera."""
    yield from settle(context)
    yield from wait(context, STILL)
    return capture(context.world, context.world.wrist_camera(), context.rng, context.tidy.view_scale)


@dataclass(frozen=True)
class LookF:
    """``look_f(R, V)``: a view of the workbench from view location V (where ``move_f`` brought the
    arm); after the last of the model's views, the workbench is perceived and the belief takes its
    tools. When they and the done tools leave a pocket of the board unaccounted for, the board is
    looked over too (``look_over_board``) and the tools found lying on it join them; one found at its
    own pocket is looked for in it, and is done when seen stowed there (``stowed_among``). The arm
    ends at V again."""

    name: str = "look_f"
    domains: tuple[str, ...] = DOMAINS
    perceiver: PerceiverFactory = default_perceiver

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, location = call.unpack("robot", "view")
        views = context.model().views
        if location not in views:
            raise SkillError(f"{call}: {location} is no view location (views: {', '.join(views)})")
        view = yield from _look(context)
        belief = context.belief
        if location in belief.view_names:
            belief.views[belief.view_names.index(location)] = view
        else:
            belief.views.append(view)
            belief.view_names.append(location)
        missing = [v for v in views if v not in belief.view_names]
        if missing:
            return SkillOutcome(True, f"view {location} taken ({', '.join(missing)} to go)")
        perceiver = self.perceiver(context)
        away = [t.object_class for t in belief.finished.values()]
        try:
            tools = perceiver.workbench(belief.views, belief.next_name, away)
        except PerceptionError as error:
            belief.forget_workbench(f"its views gave nothing: {error}")
            return SkillOutcome(False, f"the workbench could not be perceived: {error}")
        away += [t.object_class for t in tools]
        board: list[PerceivedTool] = []
        stowed: list[str] = []
        looked_over = bool(perceiver.inventory(away))  # a tool of the board is neither done nor on the workbench
        if looked_over:
            board = yield from look_over_board(context, perceiver, {t.name for t in tools}, away)
        belief.perceived(tools + board)
        stowed = yield from stowed_among(context, board, self.perceiver)
        for name in stowed:
            belief.finish(name, STOWED)
        if looked_over:
            yield from move_to(context, context.location_pose(location))  # where the plan has the arm
            belief.at = location
        if not tools and not board:
            return SkillOutcome(False, "the workbench looks empty")
        seen = ", ".join(f"{t.name} ({t.probability:.2f}{', uncertain' if t.uncertain else ''})" for t in tools)
        found = "; on the board: " + ", ".join(t.name for t in board) if board else ""
        also = f" (stowed: {', '.join(stowed)})" if stowed else ""
        return SkillOutcome(True, f"seen on the workbench: {seen or 'nothing'}{found}{also}",
                            {"tools": [t.name for t in tools], "on_board": [t.name for t in board], "stowed": stowed})


def look_over_board(context: TidyContext, perceiver: Perceiver, taken: set[str], away: list[str]
                    ) -> Gen[list[PerceivedTool]]:
    """A view from each of the board's view poses (``model.view_positions``) and the tools the
    perceiver finds lying on the board out of the stowed pockets (``Perceiver.on_board``): a tool
    knocked out of its pocket, or dropped beside it. The belief no longer knows the arm's location
    (``LookF`` brings it back to its view)."""
    belief = context.belief
    views = []
    for position in view_positions(context.world.settings.board):
        yield from move_to(context, looking_down(position.position))
        views.append((yield from _look(context)))
    belief.at = None
    stowed = list(belief.stowed_pockets().values())
    try:
        return perceiver.on_board(views, stowed, belief.next_name, set(taken), away, belief.lying)
    except PerceptionError as error:
        log.warning("look over the board: %s", error)
        return []


def pocket_around(context: TidyContext, tool: PerceivedTool) -> Pocket | None:
    """The tool's pocket when the tool is believed within ``BESIDE_POCKET`` of its rest pose, else None."""
    if tool.pocket is None:
        return None
    pocket = context.pocket(tool.pocket)
    near = math.hypot(tool.placement.x - pocket.rest.x, tool.placement.y - pocket.rest.y) <= BESIDE_POCKET
    return pocket if near else None


def stowed_among(context: TidyContext, tools: list[PerceivedTool], perceiver: PerceiverFactory) -> Gen[list[str]]:
    """Of ``tools`` (found on the board), those a look into their pocket (``look_for``, with
    ``perceiver``) sees stowed, looked for when believed at their pocket (``pocket_around``); by name."""
    stowed = []
    for tool in tools:
        pocket = pocket_around(context, tool)
        if pocket is not None and seen_stowed((yield from look_for(context, tool.name, pocket, perceiver))):
            stowed.append(tool.name)
    return stowed


@dataclass(frozen=True)
class IdentifyF:
    """``identify_f(R, T)``: a second look at tool T from above it. The second look settles the
    class: the tool is no longer uncertain (else the planner would look again and again); a new
    class renames it (``Belief.next_name``), and the outcome says so."""

    name: str = "identify_f"
    domains: tuple[str, ...] = DOMAINS
    perceiver: PerceiverFactory = default_perceiver

    def run(self, context: TidyContext, call: SkillCall) -> SkillRun:
        _robot, name = call.unpack("robot", "tool")
        belief = context.belief
        tool = belief.tools.get(name)
        if tool is None:
            raise SkillError(f"{call}: no perceived tool {name} (tools: {', '.join(belief.tools) or 'none'})")
        view = yield from _look(context)
        others = [t.object_class for t in [*belief.finished.values(), *belief.tools.values()] if t.name != name]
        again = replace(self.perceiver(context).second_look([view], tool, others), uncertain=False)
        if again.object_class == tool.object_class:
            belief.tools[name] = again
            return SkillOutcome(True, f"{name} is a {again.object_class} ({again.probability:.2f})")
        renamed = replace(again, name=belief.next_name(again.object_class, set(belief.tools) - {name}))
        del belief.tools[name]
        belief.tools[renamed.name] = renamed
        return SkillOutcome(True, f"{name} is a {renamed.object_class} ({renamed.probability:.2f}), not a "
                                  f"{tool.object_class}: now {renamed.name}", {"renamed": {name: renamed.name}})


def look_into_pocket(context: TidyContext, pocket: Pocket, height: float | None = None,
                     perceiver: PerceiverFactory = default_perceiver) -> PocketLook:
    """The tool in ``pocket`` as the wrist camera sees it from where the arm is now (above the
    pocket); ``height``: the tool's as perceived on the workbench (``Perceiver.in_pocket``)."""
    view = capture(context.world, context.world.wrist_camera(), context.rng, context.tidy.view_scale)
    return perceiver(context).in_pocket([view], pocket, height)


def over_pocket(context: TidyContext, pocket: Pocket) -> Gen[None]:
    """The arm to the look pose over ``pocket`` (``TidyContext.pocket_look_pose``); the belief has it
    at the pocket's ``above`` location."""
    yield from move_to(context, context.pocket_look_pose(pocket))
    context.belief.at = context.model().above(pocket.name)


def look_for(context: TidyContext, tool: str, pocket: Pocket,
             perceiver: PerceiverFactory = default_perceiver) -> Gen[PocketLook]:
    """Over ``pocket``, look for ``tool`` in it, against its height lying flat (``Belief.lying``, or
    as now perceived)."""
    yield from over_pocket(context, pocket)
    belief = context.belief
    perceived = belief.tools.get(tool)
    now = math.inf if perceived is None else perceived.lying_height
    height = min(belief.lying.get(pocket.name, math.inf), now)
    return look_into_pocket(context, pocket, height if height < math.inf else None, perceiver)


def seen_stowed(look: PocketLook) -> bool:
    """Whether a look into a pocket saw its tool stowed, by the one rule (``stowing.stowed``): its
    footprint within reach of the pocket pose, standing no higher than lying flat allows."""
    return look.placement is not None and stowed(look.horizontal, look.yaw, look.standing)
