"""The shadow board as boxes: a floor slab, a rim, and around every pocket one wall box per outline edge.

World frame, metres, the table top at z = 0. The tray is static (mass 0), so it cannot
wobble whatever its shape; what matters for stability is what *rests on* it: a tool in
its pocket meets the floor slab (one flat box) and, if it slides, the pocket's walls,
whose inner faces are exactly the pocket outline (``scene.Pocket.outline``, the tool's
outline grown by the clearance). Each edge a→b of the counter-clockwise outline gets a
box standing outside it (``WALL`` wide, ``DEPTH`` high); consecutive boxes meet on the
inner side, so the pocket has no gap, and the small wedges left outside a corner are
below the top, never inside a pocket. Walls are ``WALL`` wide and pockets
``scene.POCKET_GAP`` apart, so the walls of neighbours overlap (``WALL`` > half the gap)
without reaching into the neighbour (``WALL`` < the gap). A rim ``RIM`` wide closes the
tray's edge. Between pockets of rows of different heights some floor stays uncovered:
a shallow recess, not a pocket.

Boxes rather than an extruded complement: primitive boxes have exact flat faces and a
tiny collision margin, while convex-hull pieces of a complement need many thin slivers
between curved corners and jam tools at mm clearances (``libraries.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene import POCKET_GAP, Pocket
from ..settings import Area

FLOOR = 0.010
"""Thickness (m) of the tray's floor slab: a tool in its pocket rests at this height."""
DEPTH = 0.006
"""Depth (m) of a pocket: the walls' top is ``FLOOR + DEPTH`` above the table."""
WALL = 0.6 * POCKET_GAP
"""Width (m) of a pocket's wall boxes."""
RIM = 0.6 * POCKET_GAP
"""Width (m) of the tray's rim."""
COMPOUND = 16
"""Most shapes pybullet puts in one compound (a larger array crashes it): the world builds the
tray as one multibody of several compounds."""


@dataclass(frozen=True)
class Box:
    """A box of the tray: half extents (m, along its own x, y, z), centre (world, m) and yaw (rad) about z."""

    half: tuple[float, float, float]
    centre: tuple[float, float, float]
    yaw: float


def walls(outline: np.ndarray) -> list[Box]:
    """One wall box outside every edge of the counter-clockwise ``outline`` (world, (N, 2) m)."""
    out = []
    z = FLOOR + DEPTH / 2
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        d = b - a
        length = float(np.hypot(*d))
        if length < 1e-6:
            continue
        normal = np.array([d[1], -d[0]]) / length  # outward for a counter-clockwise polygon
        centre = (a + b) / 2 + normal * WALL / 2
        out.append(Box((length / 2, WALL / 2, DEPTH / 2), (float(centre[0]), float(centre[1]), z),
                       math.atan2(float(d[1]), float(d[0]))))
    return out


def tray(area: Area, pockets: tuple[Pocket, ...]) -> list[Box]:
    """Every box of the tray: floor, rim (four boxes) and each pocket's walls."""
    (cx, cy), (w, d) = area.centre, area.size
    z = FLOOR + DEPTH / 2
    boxes = [Box((w / 2, d / 2, FLOOR / 2), (cx, cy, FLOOR / 2), 0.0)]
    for sign in (-1, 1):
        boxes.append(Box((w / 2, RIM / 2, DEPTH / 2), (cx, cy + sign * (d - RIM) / 2, z), 0.0))
        boxes.append(Box((RIM / 2, d / 2 - RIM, DEPTH / 2), (cx + sign * (w - RIM) / 2, cy, z), 0.0))
    for pocket in pockets:
        boxes += walls(pocket.outline)
    return boxes
