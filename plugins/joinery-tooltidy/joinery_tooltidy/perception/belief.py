"""What the agent knows of the cell from its own observations: the belief the skills update.

The planner never sees the simulation's ground truth: it plans on ``Belief.observation()``
(the tools as perceived, ``model.Observation``) and the executive's observer reads the
fine state from the belief and from what the robot senses of itself (its gripper pose,
whether the fingers hold something). The skills update the belief: ``look_f`` collects
views and, after the last view of the workbench, puts the perceived tools in
(``perceiving``); ``identify_f`` replaces one tool's class after a second look; a pick-up
records the grasp in hand; ``stow_f`` and ``hand_over_f`` record a tool as done once
their own check of it (a look into the pocket, the person's grip) passed.

A tool's name is its perceived class and a number (``hammer_1``); a tool whose
whereabouts are lost (a drop seen by the fingers) is forgotten with the workbench's
views, so the next plan perceives the workbench again.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

import numpy as np

from joinery.perception.psdf import SurfaceCloud
from joinery.perception.render import View
from joinery.perception.scan import PerceivedObject
from joinery.se3 import Pose

from ..cell import board as _board
from ..cell.world import planar
from ..planning.model import Observation, ObservedTool
from ..scene import Placement

log = logging.getLogger(__name__)

STOWED, HANDED = "stowed", "handed"
TOP_PERCENTILE = 99.0
"""Percentile of a tool's point heights taken as its top (the highest few are noise)."""
PROFILE_BIN = 0.01
"""The bins (m) of a tool's profile along its length (``PerceivedTool.profile``)."""
PROFILE_REACH = 0.2
"""A profile covers its tool's x from minus to plus this (m): the longest tool's half length and more."""


def top(points: np.ndarray) -> float:
    """The height (m, world z; the table is at 0) of the top of a tool's measured points (N, 3)."""
    return float(np.percentile(points[:, 2], TOP_PERCENTILE))


@dataclass(frozen=True)
class PerceivedTool:
    """One tool as perceived on the workbench.

    ``probability``: the identifier's for ``object_class``; ``uncertain``: below the
    identification threshold, a second look is planned; ``placement``: the estimated
    planar pose of its object frame (registered against its pocket's outline);
    ``pocket``: the pocket whose outline fits it best (None: none of its class);
    ``fit``: the registration's residual (m); ``perceived``: the three-level
    representation (surface cloud, keypoints, frames; world frame, as seen);
    ``points``: the segment's measured points (N, 3); ``base``: the height (m) of its object
    frame, what it lies on (0 on the workbench, the board's surface on it).
    """

    name: str
    object_class: str
    probability: float
    uncertain: bool
    placement: Placement
    pocket: str | None
    fit: float
    perceived: PerceivedObject
    points: np.ndarray
    base: float = 0.0

    @property
    def frame(self) -> Pose:
        """The estimated object frame (world)."""
        return planar(self.placement, self.base)

    def profile(self, axis: int) -> np.ndarray:
        """The mean coordinate ``axis`` (1: across it, 2: up) of its points in its perceived frame in
        each ``PROFILE_BIN`` along its x (NaN where none lies), from -``PROFILE_REACH`` to +."""
        local = self.frame.inverse().transform(self.points)
        edges = np.arange(-PROFILE_REACH, PROFILE_REACH + PROFILE_BIN / 2, PROFILE_BIN)
        index = np.digitize(local[:, 0], edges) - 1
        inside = (index >= 0) & (index < len(edges) - 1)
        sums = np.bincount(index[inside], local[inside, axis], len(edges) - 1)
        counts = np.bincount(index[inside], minlength=len(edges) - 1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(counts > 0, sums / counts, np.nan)

    @property
    def lying_height(self) -> float:
        """How high (m) the tool stands above what it lies on (``top`` less ``base``)."""
        return top(self.points) - self.base


def relocated(tool: PerceivedTool, placement: Placement, height: float = 0.0) -> PerceivedTool:
    """``tool`` as seen again at ``placement`` (its object frame raised by ``height``, m): its
    perception moved rigidly there (surface, keypoints, frames, points)."""
    move = planar(placement, height) @ tool.frame.inverse()
    m = move.matrix()
    seen = tool.perceived
    cloud = SurfaceCloud(move.transform(seen.cloud.points), seen.cloud.normals @ m[:3, :3].T, seen.cloud.sigma)
    frames = tuple(replace(f, pose=m @ f.pose) for f in seen.frames)
    perceived = replace(seen, cloud=cloud, keypoints=move.transform(seen.keypoints), frames=frames)
    return replace(tool, placement=placement, perceived=perceived, points=move.transform(tool.points), base=height)


@dataclass(frozen=True)
class HeldGrasp:
    """The grasp in hand: which tool, what for (``stow``/``handover``), the grasp task the
    planner used (``stability``, ``handover`` or ``baseline``), and the gripper's pose in
    the tool's estimated object frame (from the perceived placement at the pick-up)."""

    tool: str
    purpose: str
    task: str
    gripper_in_tool: Pose


@dataclass
class Belief:
    """The agent's memory of the cell (mutable; one per run, shared by skills and the observer)."""

    views: list[View] = field(default_factory=list)
    """Workbench views captured since its last perception (``look_f``), by view location."""
    view_names: list[str] = field(default_factory=list)
    tools: dict[str, PerceivedTool] = field(default_factory=dict)
    """Perceived tools not yet done, by name."""
    done: dict[str, str] = field(default_factory=dict)
    """Tools stowed or handed over (``STOWED``/``HANDED``), by name."""
    finished: dict[str, PerceivedTool] = field(default_factory=dict)
    """The last perception of each done tool."""
    held: HeldGrasp | None = None
    at: str | None = None
    """The fine location the last move (or stow) ended at (None: not known; the observer takes the nearest)."""
    explored: bool = False
    """The workbench was perceived and nothing has been lost since."""
    rejected: dict[tuple[str, str], list[Pose]] = field(default_factory=dict)
    """Grasps (the gripper in the tool's perceived frame) that did not serve their purpose, by tool
    and purpose: one that left too little of the handle free for the person, one with which the arm
    could not bring the tool to its release pose. A pick-up for that purpose tries them last."""
    lowest: dict[str, PerceivedTool] = field(default_factory=dict)
    """The perception of each pocket's tool that stood lowest (``PerceivedTool.lying_height``), by
    pocket: the tool lying flat, as the pocket is cut (a tool that fell on its side stands higher);
    its height profile tells ``turning`` which way a tool on its side fell."""
    turns: dict[str, int] = field(default_factory=dict)
    """How often each tool was turned over (``turning``), by name."""

    @property
    def lying(self) -> dict[str, float]:
        """Each pocket's tool's height lying flat (m, the lowest it was perceived with), by pocket."""
        return {pocket: tool.lying_height for pocket, tool in self.lowest.items()}

    def observation(self) -> Observation | None:
        """The tools as the planner sees them (None: the workbench is unexplored)."""
        if not self.explored:
            return None
        tools = [ObservedTool(t.name, t.object_class, t.placement, t.uncertain, t.pocket)
                 for t in self.tools.values()]
        tools += [ObservedTool(t.name, t.object_class, t.placement, pocket=t.pocket, done=self.done[t.name])
                  for t in self.finished.values()]
        return Observation(tuple(sorted(tools, key=lambda t: t.name)))

    def perceived(self, tools: list[PerceivedTool]) -> None:
        """The workbench's perception is in: its tools replace those not done."""
        self.tools = {t.name: t for t in tools}
        self.explored = True
        for tool in tools:
            if tool.pocket is None:
                continue
            lowest = self.lowest.get(tool.pocket)
            if lowest is None or tool.lying_height < lowest.lying_height:
                self.lowest[tool.pocket] = tool
        log.info("belief: perceived %s", ", ".join(f"{t.name} ({t.probability:.2f})" for t in tools) or "no tool")

    def forget_workbench(self, why: str) -> None:
        """The workbench is no longer known (a tool was lost): perceive it again."""
        log.info("belief: workbench forgotten (%s)", why)
        self.views.clear()
        self.view_names.clear()
        self.tools.clear()
        self.explored = False

    def finish(self, tool: str, how: str) -> None:
        """``tool`` is stowed or handed over."""
        self.done[tool] = how
        if tool in self.tools:
            self.finished[tool] = self.tools.pop(tool)
        if self.held is not None and self.held.tool == tool:
            self.held = None

    def stowed_pockets(self) -> dict[str, str]:
        """The pocket of each tool believed stowed (one fitted to a pocket), by tool."""
        return {name: seen.pocket for name, seen in self.finished.items()
                if self.done.get(name) == STOWED and seen.pocket is not None}

    def reject(self, held: HeldGrasp) -> None:
        """The grasp in hand did not serve its purpose (``rejected``); the hand is empty now."""
        self.rejected.setdefault((held.tool, held.purpose), []).append(held.gripper_in_tool)
        self.held, self.at = None, None

    def reopen(self, tool: str) -> None:
        """``tool``, stowed, is found out of its pocket: it is a tool to tidy again."""
        del self.done[tool]
        self.tools[tool] = self.finished.pop(tool)

    def lost_at_pocket(self, tool: str, seen_at: Placement | None) -> None:
        """After a look into ``tool``'s pocket that did not see it stowed: the tool is where the look
        saw it (lying at the pocket floor's height ``board.FLOOR``), to be picked up from there; not
        seen there, the workbench is forgotten (perceived again)."""
        if seen_at is None or tool not in self.tools:
            self.tools.pop(tool, None)
            self.forget_workbench(f"{tool} was not seen in or at its pocket")
            return
        self.tools[tool] = relocated(self.tools[tool], seen_at, _board.FLOOR)

    def next_name(self, object_class: str, taken: set[str]) -> str:
        """A fresh name for a tool of ``object_class`` (``hammer_2`` when ``hammer_1`` is done or taken)."""
        k = 1
        while f"{object_class}_{k}" in self.done or f"{object_class}_{k}" in taken:
            k += 1
        return f"{object_class}_{k}"
