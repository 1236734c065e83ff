"""A Tool Tidy task file's own keys, read and checked into frozen settings.

Keys (every one but ``tools`` optional; lengths in metres, world frame: the Panda's
base at the origin, z up, the table top at z = 0)::

    tools: [screwdriver, hammer, spoon, brush]   # 3-6 classes of perception.objects
    stow: all                                    # `all` (every tool not handed over) or a list of classes
    handover: []                                 # classes handed to the person, one entry per tool
    workbench: {centre: [0.45, -0.27], size: [0.40, 0.36]}   # where the tools lie
    board: {centre: [0.45, 0.27], size: [0.40, 0.36]}       # the shadow board (a tray)
    handover_zone: [0.60, 0.0, 0.35]             # where the person's hand takes a tool
    clearance: 0.003                             # pocket clearance around a tool's outline
    instance_set: 0                              # which held-out instances (0: the first ones)
    grasping: task                               # task: grasps for the looked-ahead purpose; baseline: none
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Annotated, Any, Literal

from annotated_types import Ge, Interval

from joinery.perception.objects import OBJECT_CLASSES

REACH = 0.80
"""Horizontal distance (m) from the Panda's base within which every corner of the
workbench and the board must lie (and the handover zone)."""
NEAR = 0.20
"""Horizontal distance (m) from the base inside which no area may reach (the arm's own footprint)."""
TOOLS = (3, 6)
"""How many tools a scene holds (issue 12)."""


@dataclass(frozen=True)
class Area:
    """An axis-aligned rectangle on the table: ``centre`` (x, y) and ``size`` (along x, along y), m."""

    centre: tuple[float, float]
    size: tuple[Annotated[float, Ge(0.0)], Annotated[float, Ge(0.0)]]

    def corners(self) -> list[tuple[float, float]]:
        (x, y), (w, d) = self.centre, self.size
        return [(x + sx * w / 2, y + sy * d / 2) for sx in (-1, 1) for sy in (-1, 1)]

    def overlaps(self, other: Area) -> bool:
        return all(abs(a - b) < (s + t) / 2 for a, b, s, t in zip(self.centre, other.centre, self.size, other.size,
                                                                    strict=True))


@dataclass(frozen=True)
class _Section:
    """The domain's keys as written."""

    tools: tuple[str, ...]
    stow: Literal["all"] | tuple[str, ...] = "all"
    handover: tuple[str, ...] = ()
    workbench: Area = field(default_factory=lambda: Area((0.45, -0.27), (0.40, 0.36)))
    board: Area = field(default_factory=lambda: Area((0.45, 0.27), (0.40, 0.36)))
    handover_zone: tuple[float, float, float] = (0.60, 0.0, 0.35)
    clearance: Annotated[float, Interval(ge=0.001, le=0.02)] = 0.003
    instance_set: Annotated[int, Ge(0)] = 0
    grasping: Literal["task", "baseline"] = "task"


@dataclass(frozen=True)
class TidySettings:
    """A Tool Tidy task: the scene's tools (classes, in file order), what to stow and hand over.

    ``stow`` and ``handover`` list one class per tool (``stow: all`` is resolved to every
    tool not handed over; ``stow_all`` remembers it was written so).
    """

    tools: tuple[str, ...]
    stow: tuple[str, ...]
    handover: tuple[str, ...]
    workbench: Area
    board: Area
    handover_zone: tuple[float, float, float]
    clearance: float = 0.003
    instance_set: int = 0
    stow_all: bool = False
    label: str = "tooltidy"
    grasping: str = "task"
    """``task``: each pick-up plans for its looked-ahead purpose; ``baseline``: without a task model."""
    source: str = "tooltidy task"
    """The task file the settings were read from: problems found later (the workbench of a seed,
    a pose out of reach) name it."""

    @property
    def name(self) -> str:
        return self.label

    def as_dict(self) -> dict[str, Any]:
        return {"tools": list(self.tools), "stow": "all" if self.stow_all else list(self.stow),
                "handover": list(self.handover),
                "workbench": {"centre": list(self.workbench.centre), "size": list(self.workbench.size)},
                "board": {"centre": list(self.board.centre), "size": list(self.board.size)},
                "handover_zone": list(self.handover_zone), "clearance": self.clearance,
                "instance_set": self.instance_set, "grasping": self.grasping}


def _classes(key: str, written: tuple[str, ...]) -> list[str]:
    return [f"key {key}[{i}]: unknown class {c!r} (known: {', '.join(OBJECT_CLASSES)})"
            for i, c in enumerate(written) if c not in OBJECT_CLASSES]


def _more_than_exist(key: str, wanted: Counter[str], tools: Counter[str], what: str) -> list[str]:
    problems = []
    for c, n in sorted(wanted.items()):
        if c in OBJECT_CLASSES and n > tools[c]:
            have = f"only {tools[c]}" if tools[c] else "none"
            problems.append(f"key {key}: {what} {n} {c}{'s' if n > 1 else ''}, but the scene has {have} (key tools)")
    return problems


def _area_problems(key: str, area: Area) -> list[str]:
    problems = []
    if min(area.size) <= 0:
        problems.append(f"key {key}.size: the area is empty ({area.size[0]} x {area.size[1]} m)")
    far = max(math.hypot(x, y) for x, y in area.corners())
    if far > REACH:
        problems.append(f"key {key}: a corner lies {far:.3f} m from the robot's base, out of reach (at most {REACH} m)")
    nearest_x = min(max(0.0, abs(area.centre[0]) - area.size[0] / 2), abs(area.centre[0]))
    nearest_y = min(max(0.0, abs(area.centre[1]) - area.size[1] / 2), abs(area.centre[1]))
    if math.hypot(nearest_x, nearest_y) < NEAR:
        problems.append(f"key {key}: reaches within {NEAR} m of the robot's base")
    return problems


def problems(section: _Section) -> list[str]:
    """What is wrong with a section beyond its types (every problem, each naming its key)."""
    out: list[str] = []
    if not section.tools:
        out.append("key tools: the workbench is empty (name 3 to 6 tools)")
    elif not TOOLS[0] <= len(section.tools) <= TOOLS[1]:
        out.append(f"key tools: {len(section.tools)} tools; a scene holds {TOOLS[0]} to {TOOLS[1]}")
    out += _classes("tools", section.tools) + _classes("handover", section.handover)
    tools, handover = Counter(section.tools), Counter(section.handover)
    out += _more_than_exist("handover", handover, tools, "hands over")
    if section.stow != "all":
        out += _classes("stow", section.stow)
        stow = Counter(section.stow)
        out += _more_than_exist("stow", stow, tools, "stows")
        both = stow + handover
        for c, n in sorted(both.items()):
            if c in OBJECT_CLASSES and n > tools[c] >= max(stow[c], handover[c]):
                out.append(f"keys stow and handover: {stow[c]} {c} stowed and {handover[c]} handed over, "
                           f"but the scene has {tools[c]} (key tools)")
    if section.tools and not (section.stow == "all" or section.stow or section.handover):
        out.append("keys stow and handover: nothing to do (stow none and hand over none)")
    out += _area_problems("workbench", section.workbench) + _area_problems("board", section.board)
    if section.workbench.overlaps(section.board):
        out.append("keys workbench and board: the areas overlap")
    x, y, z = section.handover_zone
    if math.hypot(x, y) > REACH or z <= 0:
        out.append(f"key handover_zone: {list(section.handover_zone)} is out of reach (horizontally at most {REACH} m "
                   "from the base, above the table)")
    return out


def resolved(section: _Section, label: str, source: str) -> TidySettings:
    """The settings of a checked section of the task file ``source`` (``stow: all`` resolved)."""
    if section.stow == "all":
        left = Counter(section.tools) - Counter(section.handover)
        stow = tuple(c for c in OBJECT_CLASSES for _ in range(left[c]))
    else:
        stow = tuple(section.stow)
    return TidySettings(tuple(section.tools), stow, tuple(section.handover), section.workbench, section.board,
                        tuple(float(v) for v in section.handover_zone),  # type: ignore[arg-type]
                        section.clearance, section.instance_set, section.stow == "all", label, section.grasping,
                        source)
