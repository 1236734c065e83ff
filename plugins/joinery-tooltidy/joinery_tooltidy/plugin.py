"""The ``tooltidy`` task domain, registered through the ``joinery.domains`` entry point.

``TidyDomain`` reads and checks task files (``settings``); ``TidyCellTask`` is one task in
the simulated cell: the planner's problems for the cell as believed (``planning``), the cell
(``world``), the skills' context with the run's belief (``context``), the observer
(``observing``), progress counts and faults. Its tasks run the domain's tree (``tree.yaml``):
the first round perceives the workbench, the next plans with what was perceived.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from joinery.domains.api import Domain, Progress, TaskSettings
from joinery.domains.episode import EpisodeBase
from joinery.errors import ConfigError, GeometryError
from joinery.hookspecs import hookimpl
from joinery.planners.pipeline import Start
from joinery.planners.result import Action, State
from joinery.settings import parse, written_keys
from joinery.skills.api import SkillCall
from joinery.skills.sim.settings import SimSettings

from .cell import faults
from .cell.reach import unreachable
from .cell.stowing import why_not
from .cell.world import TIDY_SIMULATION, TidyWorld
from .observing import mismatches, observe
from .perception.belief import HANDED, STOWED, Belief
from .planning.model import TidyModel
from .planning.task import TidyPlanning
from .rounds import NODES
from .scene import Pocket, board, tools
from .settings import TidySettings, _Section, problems, resolved
from .skills.context import TidyContext, TidySkillSettings
from .skills.looking import prepare_models
from .skills.placing import HANDLE_SHARE

SKILLS = frozenset({"move_f", "look_f", "identify_f", "pick_up_for_f", "stow_f", "hand_over_f"})
"""The fine actions of the domain (each needs a skill)."""
TREE = Path(__file__).resolve().parent / "tree.yaml"
MATCH = 0.05
"""Largest distance (m) from where a tool was perceived to a true workbench pose for the audit to pair them."""


class TidyDomain:
    """Tools on a workbench put back on a shadow board or handed to a person."""

    name = "tooltidy"
    keys = written_keys(_Section)
    tree: Path | None = TREE
    nodes = NODES
    simulation = TIDY_SIMULATION

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> TidySettings:
        """Check the domain's keys; every problem, each naming its key, in one ``ConfigError``.

        Besides the types: classes, counts, reach of the areas, and whether the board
        holds a pocket for every tool (the instances' outlines: milliseconds of work).
        """
        written = parse(_Section, dict(section), source)
        found = problems(written)
        label = Path(source).stem if source.endswith((".yaml", ".yml")) else "tooltidy"
        settings = resolved(written, label, source)
        if not found:
            try:
                board(settings, tools(settings))
            except GeometryError as exc:
                found += exc.problems
        if found:
            raise ConfigError(source, found)
        return settings

    def load(self, settings: TaskSettings) -> TidyCellTask:
        assert isinstance(settings, TidySettings)
        return TidyCellTask(settings)


class TidyCellTask:
    """One Tool Tidy task in the simulated cell.

    Loading it refuses (``ConfigError`` naming the task file and key) a task with a pose the arm
    does not reach (``reach.unreachable``: the views, the handover point, each pocket's look and
    way down)."""

    def __init__(self, settings: TidySettings):
        self.settings = settings
        self.pockets: tuple[Pocket, ...] = board(settings, tools(settings))
        far = unreachable(settings, self.pockets, TidySkillSettings().view_scale)
        if far:
            raise ConfigError(settings.source, far)

    @property
    def name(self) -> str:
        return self.settings.name

    @property
    def planning(self) -> TidyPlanning:
        """The layer problems before any look: the workbench unexplored."""
        return TidyPlanning(TidyModel(self.settings, self.pockets, None))

    @property
    def skills(self) -> frozenset[str]:
        return SKILLS

    def prepare(self, progress: Callable[[str], None]) -> None:
        """Load the default identifier and keypoint models, training and storing those not stored yet
        (a line to ``progress`` for each: what, where, roughly how long); the looking skills use them."""
        prepare_models(self.settings.handover, progress)

    def start(self, simulation: SimSettings, seed: int) -> TidyEpisode:
        return TidyEpisode(self, TidyWorld(self.settings, simulation, seed), seed)


class TidyEpisode(EpisodeBase[TidyWorld]):
    """One run of a Tool Tidy task: its cell and the agent's belief, which starts knowing the board
    and no tool (the skill context holds it)."""

    def __init__(self, task: TidyCellTask, world: TidyWorld, seed: int):
        super().__init__(world, task.planning, seed)
        self.settings = task.settings
        tidy = TidySkillSettings(baseline=self.settings.grasping == "baseline")
        self.context = TidyContext(world, Belief(), task.pockets, self.rng, tidy=tidy)
        self.pockets = task.pockets

    @property
    def skill_context(self) -> TidyContext:
        return self.context

    @property
    def planning(self) -> TidyPlanning:
        """The layer problems for the cell as now believed."""
        return TidyPlanning(TidyModel(self.settings, self.pockets, self.context.belief.observation()))

    def observe(self) -> Start:
        return observe(self.context)

    def mismatches(self, expected: State, observed: State) -> list[str]:
        return mismatches(expected, observed)

    def needless(self, action: Action) -> str | None:
        if action.name == "look_f" and action.args[1] in self.context.belief.view_names:
            return "the workbench was already seen from there"
        return None

    def progress(self, state: State) -> Progress:
        """Requests met per class: a stowed (handed) tool counts for a request of its class."""
        done = {"stowed": Counter[str](), "handed": Counter[str]()}
        for f in state:
            if f[0] in done:
                done[f[0]][str(f[1]).rsplit("_", 1)[0]] += 1
        stowed = sum((done["stowed"] & Counter(self.settings.stow)).values())
        handed = sum((done["handed"] & Counter(self.settings.handover)).values())
        total_stow, total_hand = len(self.settings.stow), len(self.settings.handover)
        total = total_stow + total_hand
        return Progress((stowed + handed) / total if total else 1.0, stowed == total_stow and handed == total_hand,
                        {"tools_stowed": stowed, "tools_total": total_stow, "handovers_done": handed,
                         "handovers_total": total_hand})

    def describe(self, state: State) -> dict[str, Any]:
        belief = self.context.belief
        return {"tools": {t.name: {"class": t.object_class, "probability": round(t.probability, 3),
                                   "uncertain": t.uncertain, "pocket": t.pocket}
                          for t in belief.tools.values()},
                "done": dict(belief.done), "held": belief.held.tool if belief.held else None}

    def inject_fault(self, call: SkillCall, rng: np.random.Generator) -> str | None:
        return faults.perturb(call, self.world, rng)

    def audit(self) -> dict[str, Any]:
        """The truth beside the belief: each tool's class and whether it is really stowed (by the one
        rule, ``stowing``) or handed over by its handle; each perceived tool's class against the true
        tool nearest where it was seen; the requests met in truth (``tools_stowed``, ``handovers_done``,
        ``truth_completion``, ``truth_complete``) and where the belief claims more than the truth
        shows (``contradicts``: a tool believed stowed that is not, a handover believed done)."""
        cell = self.world
        belief = self.context.belief
        truth: dict[str, dict[str, Any]] = {}
        errors = cell.settled_stow_errors()
        for name, tool in cell.tools.items():
            error = errors[name]
            share = cell.handed_over.get(name)
            truth[name] = {"class": tool.object_class, "stowed": error.stowed,
                           "stow_error_mm": round(error.offset * 1000, 1), "stow_rise_mm": round(error.rise * 1000, 1),
                           "stow_origin_mm": round(error.origin * 1000, 1),
                           "stow_standing_mm": round(error.standing * 1000, 1),
                           "stow_yaw_deg": round(math.degrees(error.yaw), 1),
                           "tilt_deg": round(math.degrees(error.tilt), 1),
                           "handed": share is not None and share >= HANDLE_SHARE}
        identified = {}
        for seen_tool in [*belief.finished.values(), *belief.tools.values()]:
            p = seen_tool.placement
            distance = {n: float(np.hypot(*(cell.workbench_pose(n).position[:2] - np.array([p.x, p.y]))))
                        for n in cell.tools}
            nearest = min(distance, key=distance.__getitem__)
            if distance[nearest] > MATCH:  # seen elsewhere than on the workbench (after a failed stow)
                continue
            identified[seen_tool.name] = {"as": seen_tool.object_class, "tool": nearest,
                                          "correct": seen_tool.object_class == truth[nearest]["class"]}
        stowed = Counter(t["class"] for t in truth.values() if t["stowed"])
        handed = Counter(t["class"] for t in truth.values() if t["handed"])
        wanted_stow, wanted_hand = Counter(self.settings.stow), Counter(self.settings.handover)
        met = sum((stowed & wanted_stow).values()) + sum((handed & wanted_hand).values())
        total = len(self.settings.stow) + len(self.settings.handover)
        believed = {how: Counter(belief.finished[n].object_class for n, done in belief.done.items() if done == how)
                    for how in (STOWED, HANDED)}
        contradicts = [f"{name}: believed stowed, but {why_not(e.offset, e.yaw, e.standing) or 'still moving'}"
                       for name, e in errors.items() if not e.stowed
                       and believed[STOWED][cell.tools[name].object_class] > stowed[cell.tools[name].object_class]]
        contradicts += [f"{c}: {n} believed handed over, {handed[c]} in truth" for c, n in believed[HANDED].items()
                        if n > handed[c]]
        return {"tools_stowed": sum((stowed & wanted_stow).values()),
                "handovers_done": sum((handed & wanted_hand).values()),
                "truth_completion": round(met / total if total else 1.0, 3), "truth_complete": met == total,
                "contradicts": contradicts, "tools": truth, "identified": identified}


@hookimpl
def joinery_register_domains(register: Callable[[Domain], None]) -> None:
    """Register the Tool Tidy domain."""
    register(TidyDomain())
