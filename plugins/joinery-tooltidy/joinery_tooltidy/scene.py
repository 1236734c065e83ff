"""The scene of a Tool Tidy task as pure, seeded functions: instances, tool poses, the board.

World frame: the Panda's base at the origin, z up, metres; the table top is z = 0.
A tool's pose is its object frame (``perception.objects``: resting pose, bounding box
centred on x = y = 0, lowest point at z = 0) moved to (x, y) on the table and turned by
yaw about z. Tools are named ``<class>_<k>`` (k = 1, 2, ... per class, in file order).

- **Instances** are held out (``perception.keypoints.data.held_out_indices``): the k-th
  tool of a class is instance ``HELD_OUT_START + instance_set + k - 1``, never one a
  keypoint network, a classifier or a task model trains on. They do not depend on the
  seed: the shadow board is cut for this set of tools.
- **Board**: one pocket per tool, the instance's outline (convex hull of its mesh seen
  from above) grown by the clearance, long side along the board's x, packed in rows
  (shelf packing, ``POCKET_GAP`` between pockets and from the tray's rim).
- **Workbench**: seeded poses (``np.random.default_rng(seed)``, rejection sampling),
  every outline inside the area and ``TOOL_GAP`` from every other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from joinery.errors import GeometryError
from joinery.perception.keypoints.data import held_out_indices
from joinery.perception.objects import make_instance

from .geometry import area, clearance_inside, convex_hull, gap, grown, inside_rectangle, placed
from .settings import TidySettings

POCKET_GAP = 0.015
"""Wood (m) left between two pockets, and between a pocket and the tray's rim."""
TOOL_GAP = 0.03
"""Least distance (m) between two tools' outlines on the workbench (room for the fingers)."""
ATTEMPTS = 300
"""Poses drawn per tool before the placement starts again."""
RESTARTS = 40
"""Placements tried before the workbench counts as too small for the scene."""


@dataclass(frozen=True)
class Tool:
    """One tool of the scene: name, class, held-out instance index and outline (object frame, (N, 2) m)."""

    name: str
    object_class: str
    instance: int
    outline: np.ndarray

    @property
    def extent(self) -> tuple[float, float]:
        """Size (m) of the outline's bounding box along the object's x and y."""
        low, high = self.outline.min(axis=0), self.outline.max(axis=0)
        return float(high[0] - low[0]), float(high[1] - low[1])


@dataclass(frozen=True)
class Placement:
    """A planar pose on the table: (x, y) in m, yaw in rad."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class Pocket:
    """A pocket of the board for ``tool``: where the tool rests in it and its outline (world frame)."""

    name: str
    tool: str
    object_class: str
    rest: Placement
    outline: np.ndarray


@dataclass(frozen=True)
class Scene:
    """The tools and their seeded poses on the workbench, the board's pockets, the handover point."""

    tools: tuple[Tool, ...]
    poses: tuple[Placement, ...]
    pockets: tuple[Pocket, ...]
    handover: tuple[float, float, float]

    def outline_at(self, tool: Tool, pose: Placement) -> np.ndarray:
        return placed(tool.outline, pose.x, pose.y, pose.yaw)


@cache
def _outline(object_class: str, index: int) -> np.ndarray:
    hull = convex_hull(make_instance(object_class, index).mesh.vertices[:, :2])
    hull.setflags(write=False)
    return hull


def tools(settings: TidySettings) -> tuple[Tool, ...]:
    """The scene's tools with their held-out instances (independent of the seed)."""
    out: list[Tool] = []
    for object_class in settings.tools:
        k = sum(t.object_class == object_class for t in out) + 1
        index = held_out_indices(settings.instance_set + k)[-1]
        out.append(Tool(f"{object_class}_{k}", object_class, index, _outline(object_class, index)))
    return tuple(out)


def board(settings: TidySettings, scene_tools: tuple[Tool, ...]) -> tuple[Pocket, ...]:
    """One pocket per tool on the board, or ``GeometryError`` naming the task file and key when the
    board cannot hold them."""
    source = settings.source
    (cx, cy), (width, depth) = settings.board.centre, settings.board.size
    x0, y0 = cx - width / 2 + POCKET_GAP, cy - depth / 2 + POCKET_GAP
    grow = settings.clearance
    order = sorted(scene_tools, key=lambda t: (-t.extent[1], -t.extent[0], t.name))
    rows: list[list[Tool]] = []
    row_width = 0.0
    for tool in order:  # shelf packing: fill a row along x, then start the next one
        w = tool.extent[0] + 2 * grow
        if w + 2 * POCKET_GAP > width:
            raise GeometryError(source, [f"key board: a {tool.object_class} pocket is {w:.3f} m long, the board "
                                         f"{width:.3f} m wide"])
        if rows and row_width + POCKET_GAP + w <= width - 2 * POCKET_GAP:
            rows[-1].append(tool)
            row_width += POCKET_GAP + w
        else:
            rows.append([tool])
            row_width = w
    pockets: dict[str, Pocket] = {}
    y = y0
    for row in rows:
        height = max(t.extent[1] for t in row) + 2 * grow
        x = x0
        for tool in row:
            w = tool.extent[0] + 2 * grow
            low, high = tool.outline.min(axis=0), tool.outline.max(axis=0)
            rest = Placement(x + grow - float(low[0]), y + height / 2 - float((low[1] + high[1]) / 2), 0.0)
            outline = grown(placed(tool.outline, rest.x, rest.y, rest.yaw), grow)
            pockets[tool.name] = Pocket(f"pocket_{tool.name}", tool.name, tool.object_class, rest, outline)
            x += w + POCKET_GAP
        y += height + POCKET_GAP
    used = y - (cy - depth / 2)
    if used > depth + 1e-9:
        raise GeometryError(source, [f"key board: the pockets of {len(scene_tools)} tools need {used:.3f} m of the "
                                     f"board's depth, it has {depth:.3f} m"])
    out = tuple(pockets[t.name] for t in scene_tools)
    for i, a in enumerate(out):  # the packing keeps them apart; this is the guarantee
        for b in out[i + 1:]:
            if gap(a.outline, b.outline) <= 0:
                raise GeometryError(source, [f"key board: pockets {a.name} and {b.name} overlap"])
    return out


def workbench(settings: TidySettings, scene_tools: tuple[Tool, ...], seed: int) -> tuple[Placement, ...]:
    """Seeded non-overlapping tool poses inside the workbench area (``GeometryError`` naming the task
    file and key when none is found).

    Largest outline first, ``ATTEMPTS`` draws per tool; a tool with no room starts the
    whole placement again (``RESTARTS`` times), all from the one generator of ``seed``.
    """
    rng = np.random.default_rng(seed)
    (cx, cy), (width, depth) = settings.workbench.centre, settings.workbench.size
    order = sorted(range(len(scene_tools)), key=lambda i: -area(scene_tools[i].outline))
    for _ in range(RESTARTS):
        poses: dict[int, Placement] = {}
        outlines: list[np.ndarray] = []
        for i in order:
            tool = scene_tools[i]
            for _ in range(ATTEMPTS):
                pose = Placement(float(rng.uniform(cx - width / 2, cx + width / 2)),
                                 float(rng.uniform(cy - depth / 2, cy + depth / 2)),
                                 float(rng.uniform(-math.pi, math.pi)))
                outline = placed(tool.outline, pose.x, pose.y, pose.yaw)
                if inside_rectangle(outline, settings.workbench.centre, settings.workbench.size) and all(
                        gap(outline, other) >= TOOL_GAP for other in outlines):
                    poses[i] = pose
                    outlines.append(outline)
                    break
            else:
                break
        if len(poses) == len(scene_tools):
            return tuple(poses[i] for i in range(len(scene_tools)))
    raise GeometryError(settings.source, [f"key workbench: no room for {len(scene_tools)} tools {TOOL_GAP} m "
                                          f"apart ({RESTARTS} placements of {ATTEMPTS} draws per tool, seed {seed})"])


def layout(settings: TidySettings, seed: int) -> Scene:
    """The whole scene for ``seed``: tools, their poses, the board and the handover point."""
    scene_tools = tools(settings)
    return Scene(scene_tools, workbench(settings, scene_tools, seed), board(settings, scene_tools),
                 settings.handover_zone)


def fits(tool: Tool, pocket: Pocket) -> float:
    """The clearance (m) the tool has in its pocket when it rests there (negative: it does not fit)."""
    return clearance_inside(placed(tool.outline, pocket.rest.x, pocket.rest.y, pocket.rest.yaw), pocket.outline)
