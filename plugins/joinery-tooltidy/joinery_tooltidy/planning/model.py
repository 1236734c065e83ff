"""The planner's world of a Tool Tidy task: places, fine locations and the tools as observed.

Tools enter the planner only as observations (``Observation``: each tool's perceived
class, pose and whether its identification is uncertain); before the workbench is
perceived (``observation=None``) the planner knows no tool at all. The board and the
handover point are known beforehand (``scene.Pocket``: the board is cut for the task's tools).

Coarse places: ``home``, ``workbench``, ``board``, ``person``. Fine locations (world
frame, m; a pose is the gripper's target, orientation left to the skills):

- ``home`` (area home); ``view_1`` ... ``view_N`` over the workbench (area workbench);
  ``above_board`` (board) and ``handover`` (person, the handover pose): the transit
  locations, each next to every other;
- per observed tool T: ``above_T`` (hover, next to ``view_1``) and ``at_T`` (where T
  lies, next to ``above_T``), area workbench;
- per pocket Q: ``above_Q`` (next to ``above_board``), ``approach_Q`` and ``in_Q`` (the
  target where its tool rests), area board.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from functools import cached_property

from joinery.se3 import Pose

from ..scene import Placement, Pocket
from ..settings import Area, TidySettings

ROBOT = "rob"
HOME, WORKBENCH, BOARD, PERSON = "home", "workbench", "board", "person"
PLACES = (HOME, WORKBENCH, BOARD, PERSON)
VIEWS = 3
"""View poses over the workbench the perceive action looks from."""
VIEW_HEIGHT = 0.50
HOVER = 0.25
APPROACH = 0.10
HOME_POSE = (0.30, 0.0, 0.50)


def view_positions(area: Area) -> tuple[Pose, ...]:
    """Where the wrist camera looks down at ``area`` from: ``VIEWS`` points along its x at ``VIEW_HEIGHT``."""
    (cx, cy), (w, _) = area.centre, area.size
    return tuple(Pose.translation_only(cx + (k - (VIEWS - 1) / 2) * w / VIEWS, cy, VIEW_HEIGHT) for k in range(VIEWS))


@dataclass(frozen=True)
class ObservedTool:
    """A tool as perceived: its name, perceived class, planar pose, whether a second look is
    needed, the pocket its outline fits best (None: not known), and ``done`` (``stowed`` or
    ``handed``: where it went; None: it lies on the workbench or is in the hand)."""

    name: str
    object_class: str
    pose: Placement
    uncertain: bool = False
    pocket: str | None = None
    done: str | None = None


@dataclass(frozen=True)
class Observation:
    """What perceiving the workbench showed: the tools seen on it."""

    tools: tuple[ObservedTool, ...]


@dataclass(frozen=True)
class Location:
    """A fine location: name, coarse place (``area``) and the gripper's target position."""

    name: str
    area: str
    pose: Pose


@dataclass(frozen=True)
class TidyModel:
    """A task's goals by class, the board's pockets, and the workbench as observed (None: unexplored)."""

    settings: TidySettings
    pockets: tuple[Pocket, ...]
    observation: Observation | None = None

    @property
    def explored(self) -> bool:
        return self.observation is not None

    @property
    def tools(self) -> tuple[ObservedTool, ...]:
        return () if self.observation is None else self.observation.tools

    @cached_property
    def tool_names(self) -> frozenset[str]:
        return frozenset(t.name for t in self.tools)

    @property
    def on_bench(self) -> tuple[ObservedTool, ...]:
        """The observed tools not yet stowed or handed over."""
        return tuple(t for t in self.tools if t.done is None)

    # -- matching the task's classes to the observed tools ---------------------------
    @cached_property
    def own_pocket(self) -> dict[str, str]:
        """Each observed tool and the pocket cut for its class (a tool handed over or with none is left out).

        A stowed tool keeps the pocket it is in; then each tool gets the free pocket its outline
        fits (``ObservedTool.pocket``), the rest the free pockets of their class in name order.
        """
        out: dict[str, str] = {}
        free: dict[str, list[str]] = {}
        for p in self.pockets:
            free.setdefault(p.object_class, []).append(p.name)
        ranked = sorted((t for t in self.tools if t.done != "handed"),
                        key=lambda t: (t.done is None, t.pocket is None, t.name))
        for tool in ranked:
            pool = free.get(tool.object_class, [])
            pick = tool.pocket if tool.pocket in pool else (pool[0] if pool else None)
            if pick is not None:
                out[tool.name] = pick
                pool.remove(pick)
        return out

    @cached_property
    def _assignment(self) -> tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]:
        """(stowed tools, handed-over tools, unseen requests ``unseen_<class>_<k>``) from the task's classes."""
        if not self.explored:
            return (), (), ()
        by_class: dict[str, list[ObservedTool]] = {}
        for tool in sorted(self.tools, key=lambda t: t.name):
            by_class.setdefault(tool.object_class, []).append(tool)
        stow: list[str] = []
        handover: list[str] = []
        unseen: list[str] = []
        missing: Counter[str] = Counter()
        for wanted, out, how in ((self.settings.stow, stow, "stowed"), (self.settings.handover, handover, "handed")):
            for c in wanted:
                pool = by_class.get(c, [])
                fit = [t for t in pool if t.done in (None, how) and (how == "handed" or t.name in self.own_pocket)]
                pick = min(fit, key=lambda t: (t.done is None, t.name)).name if fit else None  # done ones first
                if pick is None:
                    missing[c] += 1
                    unseen.append(f"unseen_{c}_{missing[c]}")
                    out.append(unseen[-1])
                else:
                    pool[:] = [t for t in pool if t.name != pick]
                    out.append(pick)
        return tuple(stow), tuple(handover), tuple(unseen)

    @property
    def stow_goals(self) -> tuple[str, ...]:
        return self._assignment[0]

    @property
    def handover_goals(self) -> tuple[str, ...]:
        return self._assignment[1]

    @property
    def unseen(self) -> tuple[str, ...]:
        """Requests no observed tool answers (``unseen_<class>_<k>``)."""
        return self._assignment[2]

    # -- locations --------------------------------------------------------------------
    @staticmethod
    def above(name: str) -> str:
        return f"above_{name}"

    @staticmethod
    def at(tool: str) -> str:
        return f"at_{tool}"

    @staticmethod
    def approach(pocket: str) -> str:
        return f"approach_{pocket}"

    @staticmethod
    def target(pocket: str) -> str:
        return f"in_{pocket}"

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(f"view_{k}" for k in range(1, VIEWS + 1))

    @cached_property
    def locations(self) -> dict[str, Location]:
        s = self.settings
        (bx, by) = s.board.centre
        out = [Location(HOME, HOME, Pose.translation_only(*HOME_POSE))]
        out += [Location(v, WORKBENCH, pose) for v, pose in zip(self.views, view_positions(s.workbench), strict=True)]
        out += [Location(self.above(BOARD), BOARD, Pose.translation_only(bx, by, VIEW_HEIGHT)),
                Location("handover", PERSON, Pose.translation_only(*s.handover_zone))]
        for tool in self.on_bench:
            p = tool.pose
            out += [Location(self.above(tool.name), WORKBENCH, Pose.translation_only(p.x, p.y, HOVER)),
                    Location(self.at(tool.name), WORKBENCH, Pose.translation_only(p.x, p.y, 0.0))]
        for pocket in self.pockets:
            r = pocket.rest
            out += [Location(self.above(pocket.name), BOARD, Pose.translation_only(r.x, r.y, HOVER)),
                    Location(self.approach(pocket.name), BOARD, Pose.translation_only(r.x, r.y, APPROACH)),
                    Location(self.target(pocket.name), BOARD, Pose.translation_only(r.x, r.y, 0.0))]
        return {loc.name: loc for loc in out}

    def pocket_of(self, location: str) -> str | None:
        """The pocket whose above, approach or target location ``location`` is (None: no pocket's)."""
        return next((p.name for p in self.pockets
                     if location in (self.above(p.name), self.approach(p.name), self.target(p.name))), None)

    def near(self, tool: str) -> frozenset[str]:
        """The locations of ``tool`` and of its own pocket (hover, table, above, approach, target)."""
        out = {self.above(tool), self.at(tool)} if tool in {t.name for t in self.on_bench} else set()
        if tool in self.own_pocket:
            q = self.own_pocket[tool]
            out |= {self.above(q), self.approach(q), self.target(q)}
        return frozenset(out)

    @property
    def transit(self) -> tuple[str, ...]:
        return (HOME, self.views[0], self.above(BOARD), "handover")

    def edges(self, only: frozenset[str] | None = None) -> tuple[tuple[str, str], ...]:
        """Fine moves (either direction); with ``only`` (tool and pocket names), the tool and pocket edges
        of those tools and pockets alone (pruning)."""
        transit = self.transit
        pairs = [(a, b) for i, a in enumerate(transit) for b in transit[i + 1:]]
        pairs += list(zip(self.views[:-1], self.views[1:], strict=True))
        for tool in self.on_bench:
            if only is None or tool.name in only:
                pairs += [(self.views[0], self.above(tool.name)), (self.above(tool.name), self.at(tool.name))]
        for pocket in self.pockets:
            if only is None or pocket.name in only or any(self.own_pocket.get(t) == pocket.name for t in only):
                q = pocket.name
                pairs += [(self.above(BOARD), self.above(q)), (self.above(q), self.approach(q)),
                          (self.approach(q), self.target(q))]
        return tuple(pairs)

    @cached_property
    def neighbours(self) -> dict[str, frozenset[str]]:
        out: dict[str, set[str]] = {name: set() for name in self.locations}
        for a, b in self.edges():
            out[a].add(b)
            out[b].add(a)
        return {k: frozenset(v) for k, v in out.items()}
