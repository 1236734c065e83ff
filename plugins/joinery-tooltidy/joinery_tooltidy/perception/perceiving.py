"""Perception in the loop: the wrist camera's views of the cell → the tools as perceived.

Pure functions of the views (depth, colour, camera; never the renderer's labels nor the
simulation's poses). World frame, metres, radians. ``Perceiver.workbench`` runs, top to bottom:

1. **Measure** every view (``perception.measurement.measure`` over every returning pixel)
   and back-project it into world points with their σ.
2. **Crop** to the workbench (``settings.workbench`` grown by ``WORKBENCH_MARGIN``).
3. **Segment** the table top (``perception.segmentation.segment_table_top``: RANSAC plane,
   DBSCAN clusters): one segment per tool.
4. **Identify** each segment (``perception.identification.Identifier``) under the board's
   inventory: the segments are matched to the classes of the pockets still to be filled
   (``assign_classes``), so a workbench never holds more tools of a class than the board has
   pockets for; below the threshold the tool is ``uncertain``.
5. **Fuse** its surface (``perception.scan.perceive_segment`` on the segment's pixels of every
   view): a pSDF volume integrating each view's measured depth on the segment only.
6. **Keypoints** (the same function): its class's network detects them in every view that shows
   enough of the segment; triangulated over the views, they give the keypoint frames: a
   ``perception.scan.PerceivedObject``.
7. **Pose**: the segment's top-down footprint (its convex hull) is registered
   (``perception.registration.register_planar``, 2D ICP) against the outline of every pocket of its
   class brought into the pocket's rest frame (the tool's outline grown by the clearance), from the
   footprint's principal axis in both directions (and across it when the footprint is nearly round);
   the lowest residual gives the placement of the object frame, the pocket and the fit. No pocket of
   its class: the placement is the footprint's principal axis and centre (yaw up to a half turn).

``second_look`` identifies a tool again from new views (the segment over its footprint), among
the classes the inventory leaves for it;
``in_pocket`` finds the tool lying in a pocket from a view above it (points above the
known board's surface near the pocket outline) and registers it against the outline;
``on_board`` finds the tools lying on the board out of the stowed pockets (a tool knocked out
of its pocket, or dropped beside it).
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import open3d as o3d
from scipy.optimize import linear_sum_assignment

from joinery.errors import PerceptionError
from joinery.perception.identification import Identifier
from joinery.perception.keypoints.model import TrainedModel
from joinery.perception.measurement import Measurement, measure
from joinery.perception.registration import principal_axis, register_planar
from joinery.perception.render import View
from joinery.perception.scan import perceive_segment
from joinery.perception.segmentation import Segment, Segmentation, TablePlane, segment_of, segment_table_top

from ..cell import board as _board
from ..geometry import convex_hull, outside
from ..scene import Placement, Pocket
from ..settings import Area, TidySettings
from .belief import PerceivedTool, top

log = logging.getLogger(__name__)

WORKBENCH_MARGIN = 0.05
"""Points this far (m) outside the workbench (or the board) still count (a tool at its edge, the table round it)."""
NEAR = 0.03
"""A second look takes the points within this distance (m) of the tool's footprint."""
POCKET_MARGIN = 0.025
"""A look into a pocket takes the points within this distance (m) outside its outline (a tool half out of it)."""
ABOVE = 0.0025
"""Least height (m) above the known board's surface of a tool's point in a pocket (the segmentation's
``min_height``); a point with σ must stand 3 σ up too."""
STOWED_MARGIN = 0.004
"""A look over the board leaves out the points this close (m) to a stowed pocket's outline (its tool)."""
SIDE = 0.01
"""Points this close (m) outside the tray and below its top are its outer faces (mixed pixels at a slant)."""
MAX_SIGMA = 0.002
"""Points measured worse than this (m; mixed pixels across the walls' edges) are left out of a pocket look."""
EDGE = 0.002
"""The board's wall tops are taken this much (m) wider than they are (their inner faces are no tool)."""
CLUSTER_EPS = 0.005
"""DBSCAN radius (m) of the pocket look: as the segmentation's."""
POCKET_CLUSTER = 150
"""Fewest points of a cluster in a pocket look (a tool seen from above a pocket has thousands)."""
OUT_PERCENTILE = 99.5
"""Percentile of the distances of a pocket look's points outside the outline taken as the tool's overhang."""
MIN_POINTS = 30
"""Fewest points a footprint needs to be registered."""
LEAST_PROBABILITY = 1e-9
"""Floor of a class probability in the inventory matching (its cost is minus its logarithm)."""


@dataclass(frozen=True)
class PocketLook:
    """What a look into a pocket found: the tool's estimated placement (None: the pocket looks
    empty), its horizontal (m) and yaw (rad) error from the pocket's rest pose, the points used,
    how far (m) they stand out of the pocket's outline (``OUT_PERCENTILE``) and how much higher (m)
    their top stands than the tool's would lying in the pocket (``standing``: 0 when the tool's
    height was not given).

    ``horizontal`` is the registration's, or, when larger, ``outside`` plus the clearance: a tool
    standing out of its pocket by d is at least d plus the clearance off its rest (the registration
    alone underestimates that when the tool's far side is hidden from the camera).
    """

    placement: Placement | None
    horizontal: float
    yaw: float
    points: int
    outside: float = 0.0
    standing: float = 0.0


@dataclass(frozen=True)
class Fit:
    """A footprint's registration: the placement of the object frame, the pocket (None: none of
    its class) and the mean distance (m) of the footprint's boundary from the outline's."""

    placement: Placement
    pocket: str | None
    residual: float


@dataclass(frozen=True)
class Cloud:
    """Measured world points (N, 3), their σ (N,), the view (N,) and flat pixel index (N,) of each."""

    points: np.ndarray
    sigma: np.ndarray
    view: np.ndarray
    pixel: np.ndarray

    def subset(self, keep: np.ndarray) -> Cloud:
        return Cloud(self.points[keep], self.sigma[keep], self.view[keep], self.pixel[keep])


@dataclass(frozen=True)
class Segmented:
    """The workbench's views measured (steps 1 to 3): each view's measurement, the cloud over the
    workbench and its segmentation (segment indices index the cloud)."""

    measured: tuple[Measurement, ...]
    cloud: Cloud
    segmentation: Segmentation


def _measure(views: Sequence[View], what: str) -> tuple[list[Measurement], Cloud]:
    if not views:
        raise PerceptionError(f"{what}: no view to perceive from")
    measured, points, sigma, number, pixel = [], [], [], [], []
    for i, view in enumerate(views):
        if not (view.depth > 0).any():
            raise PerceptionError(f"{what}: view {i} from the camera at {np.round(view.camera.centre, 3).tolist()} "
                                  "has no depth return")
        m = measure(replace(view, mask=view.depth > 0))
        keep = np.flatnonzero(m.depth.reshape(-1) > 0)
        measured.append(m)
        points.append(m.camera.back_project(m.depth).reshape(-1, 3)[keep])
        sigma.append(m.sigma.reshape(-1)[keep])
        number.append(np.full(len(keep), i))
        pixel.append(keep)
    return measured, Cloud(np.concatenate(points), np.concatenate(sigma).astype(float), np.concatenate(number),
                            np.concatenate(pixel))


def _over(area: Area, xy: np.ndarray, margin: float = WORKBENCH_MARGIN) -> np.ndarray:
    """Which points (N, 2) lie over ``area`` grown by ``margin`` (m)."""
    (cx, cy), (w, d) = area.centre, area.size
    return (np.abs(xy[:, 0] - cx) <= w / 2 + margin) & (np.abs(xy[:, 1] - cy) <= d / 2 + margin)


# -- plane geometry ----------------------------------------------------------------------
def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _in_frame(outline: np.ndarray, place: Placement) -> np.ndarray:
    """A world polygon brought into the frame of ``place``."""
    return (outline - np.array([place.x, place.y])) @ _rotation(place.yaw)


def _register(footprint: np.ndarray, outline: np.ndarray, yaws: Sequence[float] = (), axes: bool = True
             ) -> tuple[Placement, float]:
    """The placement of the frame an outline (object frame, (M, 2)) is drawn in that best fits the
    top-down footprint points (N, 2, world), and the fit's mean residual (m): their convex hull laid
    onto it (``perception.registration.register_planar``, from ``yaws`` and, with ``axes``, the
    principal axes)."""
    fit = register_planar(convex_hull(footprint), outline, yaws, axes)
    return Placement(fit.x, fit.y, fit.yaw), fit.residual


def _yaw_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def assign_classes(probabilities: Sequence[dict[str, float]], inventory: Counter[str]) -> list[tuple[str, float]]:
    """The class of each segment, given every class's probability for it, when the workbench holds
    at most ``inventory`` tools of each class: the matching of segments to the inventory's tools
    of greatest joint probability (``scipy.optimize.linear_sum_assignment``). A matched segment
    gets its probability renormalised over the inventory's classes; a segment left over (more
    segments than tools) keeps its most probable class, with its probability halved (uncertain)."""
    slots = sorted(inventory.elements())
    out = [(c, q / 2) for c, q in (max(p.items(), key=lambda item: item[1]) for p in probabilities)]
    if not slots or not probabilities:
        return out
    cost = np.array([[-math.log(max(p.get(c, 0.0), LEAST_PROBABILITY)) for c in slots] for p in probabilities])
    for row, column in zip(*linear_sum_assignment(cost), strict=True):
        p, object_class = probabilities[row], slots[column]
        within = sum(p.get(c, 0.0) for c in inventory)
        out[row] = object_class, p.get(object_class, 0.0) / within if within > 0 else 0.0
    return out


# -- the pipeline ----------------------------------------------------------------------------
class Perceiver:
    """The perception pipeline of one task's cell (module docstring): its settings and pockets, the
    identifier, the keypoint network of every class (``keypoints(class)``) and the identification
    threshold."""

    def __init__(self, settings: TidySettings, pockets: tuple[Pocket, ...], identifier: Identifier,
                 keypoints: Callable[[str], TrainedModel], threshold: float = 0.8,
                 keypoint_classes: frozenset[str] | None = None):
        self.settings, self.pockets, self.identifier = settings, pockets, identifier
        self.keypoints, self.threshold = keypoints, threshold
        self.keypoint_classes = keypoint_classes
        """The classes whose keypoints are triangulated (None: every class); the others get their surface only."""
        self._tray = _board.tray(settings.board, pockets)

    # -- the workbench -----------------------------------------------------------------------
    def segment(self, views: Sequence[View]) -> Segmented:
        """Measure the views, keep the points over the workbench and segment them (steps 1 to 3);
        PerceptionError when there is no view, no depth, no point over the workbench or no table."""
        measured, cloud = _measure(views, "workbench perception")
        over = _over(self.settings.workbench, cloud.points[:, :2])
        if not over.any():
            raise PerceptionError(f"workbench perception: none of the {len(cloud.points)} measured points of "
                                  f"{len(views)} view(s) lies over the workbench at {self.settings.workbench.centre}")
        cloud = cloud.subset(over)
        return Segmented(tuple(measured), cloud, segment_table_top(cloud.points, sigma=cloud.sigma))

    def inventory(self, away: Iterable[str] = ()) -> Counter[str]:
        """The classes of the board's pockets, one per tool, less ``away`` (classes of tools known to
        be off the workbench: stowed, handed over, or on it already)."""
        left = Counter(p.object_class for p in self.pockets)
        left.subtract(away)
        return +left

    def workbench(self, views: Sequence[View], names: Callable[[str, set[str]], str], away: Iterable[str] = ()
                  ) -> list[PerceivedTool]:
        """The tools on the workbench seen in ``views``, named by ``names(class, taken)``
        (``Belief.next_name``), identified under the inventory less ``away`` (``assign_classes``);
        PerceptionError as ``segment`` raises it. A segment that yields no tool (too few pixels, no
        surface) is left out with a warning."""
        start = time.perf_counter()
        segmented = self.segment(views)
        plane = segmented.segmentation.plane
        segments = segmented.segmentation.segments
        found = [self.identifier.identify(s, plane.normal.tolist(), plane.offset).probabilities for s in segments]
        classes = assign_classes(found, self.inventory(away))
        tools = [tool for _, tool in self._tools(segments, classes, segmented.cloud, views, segmented.measured,
                                                 names, set())]
        log.info("workbench: %d view(s), %d points over it, %d tool(s) (%s), %.2f s", len(views),
                 len(segmented.cloud.points), len(tools),
                 ", ".join(f"{t.name} {t.probability:.2f}" for t in tools), time.perf_counter() - start)
        return tools

    def _tools(self, segments: Sequence[Segment], classes: Sequence[tuple[str, float]], cloud: Cloud,
               views: Sequence[View], measured: Sequence[Measurement], names: Callable[[str, set[str]], str],
               taken: set[str]) -> list[tuple[int, PerceivedTool]]:
        """Each segment with its class as a perceived tool (``_tool``), with the segment's index, named
        by ``names(class, taken)``, ``taken`` grown by each; a segment that yields no tool (too few
        pixels, no surface: a sliver at the crop's edge) is left out with a warning."""
        out = []
        for i, (segment, (object_class, probability)) in enumerate(zip(segments, classes, strict=True)):
            try:
                tool = self._tool(segment, object_class, probability, cloud, views, measured, names, taken)
            except PerceptionError as error:
                log.warning("a %s segment of %d points left out: %s", object_class, len(segment), error)
                continue
            taken.add(tool.name)
            out.append((i, tool))
        return out

    def _tool(self, segment: Segment, object_class: str, probability: float, cloud: Cloud, views: Sequence[View],
              measured: Sequence[Measurement], names: Callable[[str, set[str]], str], taken: set[str]
              ) -> PerceivedTool:
        """One segment identified as ``object_class`` as a perceived tool (steps 5 to 7 of the module docstring)."""
        wanted = self.keypoint_classes is None or object_class in self.keypoint_classes
        perceived = perceive_segment(object_class, views, measured, _masks(cloud.subset(segment.indices), views),
                                     self.keypoints(object_class) if wanted else None)
        fit = self.fit(object_class, segment.points[:, :2])
        return PerceivedTool(names(object_class, taken), object_class, probability, probability < self.threshold,
                             fit.placement, fit.pocket, fit.residual, perceived, segment.points)

    def fit(self, object_class: str, footprint: np.ndarray) -> Fit:
        """The placement of a tool of ``object_class`` whose top-down footprint is ``footprint``
        (N, 2, world): registered against each pocket of its class, the best one kept."""
        if len(footprint) < MIN_POINTS:
            raise PerceptionError(f"a {object_class} footprint of {len(footprint)} points is too small to place "
                                  f"(at least {MIN_POINTS})")
        best: Fit | None = None
        for pocket in self.pockets:
            if pocket.object_class == object_class:
                placement, residual = _register(footprint, _in_frame(pocket.outline, pocket.rest))
                if best is None or residual < best.residual:
                    best = Fit(placement, pocket.name, residual)
        if best is not None:
            return best
        axis, _ = principal_axis(footprint)
        along = footprint @ _rotation(axis)
        centre = (along.min(axis=0) + along.max(axis=0)) / 2 @ _rotation(axis).T
        return Fit(Placement(float(centre[0]), float(centre[1]), axis), None, math.inf)

    # -- a second look -----------------------------------------------------------------------
    def second_look(self, views: Sequence[View], tool: PerceivedTool, away: Iterable[str] = ()) -> PerceivedTool:
        """``tool`` identified again from ``views`` (the segment over its footprint) among the classes
        the inventory less ``away`` leaves (every class when it leaves none): the same tool with the
        new probability, or, when the class changed, perceived anew as that class."""
        measured, cloud = _measure(views, f"second look at {tool.name}")
        footprint = convex_hull(tool.points[:, :2])
        cloud = cloud.subset(outside(footprint, cloud.points[:, :2]) <= NEAR)
        if len(cloud.points) < MIN_POINTS:
            raise PerceptionError(f"second look at {tool.name}: the views show only {len(cloud.points)} points "
                                  f"near its footprint at ({tool.placement.x:.3f}, {tool.placement.y:.3f})")
        segmentation = segment_table_top(cloud.points, sigma=cloud.sigma)
        inside = [int(np.sum(outside(footprint, s.points[:, :2]) <= 0)) for s in segmentation.segments]
        if not inside or max(inside) == 0:
            raise PerceptionError(f"second look at {tool.name}: nothing stands where it was seen at "
                                  f"({tool.placement.x:.3f}, {tool.placement.y:.3f})")
        segment = segmentation.segments[int(np.argmax(inside))]
        found = self.identifier.identify(segment, segmentation.plane.normal.tolist(), segmentation.plane.offset)
        [(object_class, probability)] = assign_classes([found.probabilities], self.inventory(away))
        log.info("second look at %s (%s %.2f): %s %.2f from %d point(s) (most probable of all: %s %.2f)", tool.name,
                 tool.object_class, tool.probability, object_class, probability, len(segment), found.object_class,
                 found.probability)
        if object_class == tool.object_class:
            return replace(tool, probability=probability, uncertain=probability < self.threshold)
        return self._tool(segment, object_class, probability, cloud, views, measured, lambda _c, _t: tool.name, set())

    # -- a look into a pocket ----------------------------------------------------------------
    def in_pocket(self, views: Sequence[View], pocket: Pocket, height: float | None = None) -> PocketLook:
        """The tool lying in ``pocket`` seen from above it: the points standing ``ABOVE`` the known
        board's surface within ``POCKET_MARGIN`` of its outline, their clusters reaching into the
        outline, registered against the outline (placement None: the pocket looks empty). With the
        tool's ``height`` (its ``top`` on the workbench), ``standing`` tells a tool propped on a
        wall from one lying flat."""
        _, cloud = _measure(views, f"look into {pocket.name}")
        xy = cloud.points[:, :2]
        near = (outside(pocket.outline, xy) <= POCKET_MARGIN) & (cloud.sigma <= MAX_SIGMA)
        points, sigma = cloud.points[near], cloud.sigma[near]
        points = points[points[:, 2] > self._board_top(points[:, :2]) + np.maximum(ABOVE, 3 * sigma)]
        cluster = _inside_clusters(points, pocket.outline)
        if len(cluster) == 0:
            log.info("look into %s: empty (%d point(s) above the board)", pocket.name, len(points))
            return PocketLook(None, math.inf, math.inf, len(cluster))
        # a released tool drops in turned a little, never half a turn: ICP starts from the pocket's yaw only
        local, residual = _register(cluster[:, :2], _in_frame(pocket.outline, pocket.rest), (pocket.rest.yaw,),
                                   axes=False)
        rest = pocket.rest
        overhang = max(0.0, float(np.percentile(outside(pocket.outline, cluster[:, :2]), OUT_PERCENTILE)))
        fitted = math.hypot(local.x - rest.x, local.y - rest.y)
        horizontal, yaw = max(fitted, overhang + self.settings.clearance if overhang > 0 else 0.0), \
            _yaw_error(local.yaw, rest.yaw)
        standing = 0.0 if height is None else max(0.0, top(cluster) - _board.FLOOR - height)
        log.info("look into %s: %d point(s), %.1f mm (registered %.1f mm, %.1f mm out of it) and %.1f° from rest "
                 "(fit %.1f mm), standing %.1f mm high", pocket.name, len(cluster), horizontal * 1000, fitted * 1000,
                 overhang * 1000, math.degrees(yaw), residual * 1000, standing * 1000)
        return PocketLook(local, horizontal, yaw, len(cluster), overhang, standing)

    # -- a look over the board -------------------------------------------------------------
    def on_board(self, views: Sequence[View], stowed: Sequence[str], names: Callable[[str, set[str]], str],
                 taken: set[str], away: Iterable[str] = (), lying: dict[str, float] | None = None
                 ) -> list[PerceivedTool]:
        """The tools lying on the board out of the pockets ``stowed`` (whose tools are believed in
        them) seen in ``views``: the points standing ``ABOVE`` the known board's surface over the
        board (grown by ``WORKBENCH_MARGIN``), less those within ``STOWED_MARGIN`` of a stowed
        pocket's outline, in clusters (``_clusters``, the largest as many as the inventory less
        ``away`` leaves tools); each identified under that inventory and perceived as on the
        workbench (steps 5 to 7). What a tool lies on
        (``PerceivedTool.base``: the pocket floor or the walls' top) is its top less its height
        lying flat (``lying``, by pocket, as ``Belief.lying``) where known, else the board's
        surface under most of it. Named by ``names(class, taken)``, ``taken`` grown by each."""
        start = time.perf_counter()
        measured, cloud = _measure(views, "look over the board")
        xy = cloud.points[:, :2]
        keep = _over(self.settings.board, xy) & (cloud.sigma <= MAX_SIGMA)
        for name in stowed:
            keep &= outside(self._pocket(name).outline, xy) > STOWED_MARGIN
        cloud = cloud.subset(keep)
        board, xy = self.settings.board, cloud.points[:, :2]
        surface = self._board_top(xy)
        side = _over(board, xy, SIDE) & ~_over(board, xy, 0.0)
        surface[side] = _board.FLOOR + _board.DEPTH  # the tray's outer faces, seen at a slant
        above = np.flatnonzero(cloud.points[:, 2] > surface + np.maximum(ABOVE, 3 * cloud.sigma))
        missing = self.inventory(away)
        clusters = sorted((above[members] for members in _clusters(cloud.points[above])), key=len, reverse=True)
        clusters = clusters[:missing.total()]  # the board can hide no more tools than are missing; specks are small
        planes = [TablePlane(np.array([0.0, 0.0, 1.0]), -float(np.median(surface[c])), 0) for c in clusters]
        pairs = list(zip(clusters, planes, strict=True))
        segments = [segment_of(cloud.points, indices, plane, sigma=cloud.sigma) for indices, plane in pairs]
        found = [self.identifier.identify(segment, plane.normal.tolist(), plane.offset).probabilities
                 for segment, plane in zip(segments, planes, strict=True)]
        tools = []
        for i, tool in self._tools(segments, assign_classes(found, missing), cloud, views, measured, names, taken):
            flat = (lying or {}).get(tool.pocket or "")
            base = -planes[i].offset if flat is None else float(np.clip(top(tool.points) - flat, _board.FLOOR,
                                                                        _board.FLOOR + _board.DEPTH))
            tools.append(replace(tool, base=base))
        log.info("board: %d view(s), %d points above it out of %d stowed pocket(s), %d tool(s) (%s), %.2f s",
                 len(views), len(above), len(stowed), len(tools),
                 ", ".join(f"{t.name} {t.probability:.2f}" for t in tools), time.perf_counter() - start)
        return tools

    def _pocket(self, name: str) -> Pocket:
        return next(p for p in self.pockets if p.name == name)

    def _board_top(self, xy: np.ndarray) -> np.ndarray:
        """Height (N,) of the known board's top surface under points (N, 2); 0 off the board."""
        top = np.zeros(len(xy))
        for b in self._tray:
            local = (xy - np.array(b.centre[:2])) @ _rotation(b.yaw)
            over = (np.abs(local[:, 0]) <= b.half[0] + EDGE) & (np.abs(local[:, 1]) <= b.half[1] + EDGE)
            top = np.where(over, np.maximum(top, b.centre[2] + b.half[2]), top)
        return top


def _masks(cloud: Cloud, views: Sequence[View]) -> list[np.ndarray]:
    """Per view, the pixels (H, W) whose points are in ``cloud``."""
    out = []
    for i, view in enumerate(views):
        mask = np.zeros(view.depth.size, dtype=bool)
        mask[cloud.pixel[cloud.view == i]] = True
        out.append(mask.reshape(view.depth.shape))
    return out


def _clusters(points: np.ndarray) -> list[np.ndarray]:
    """The DBSCAN clusters of at least ``POCKET_CLUSTER`` points (each a mask (N,)): tools seen above
    the board, not the specks at its walls' edges."""
    if len(points) < POCKET_CLUSTER:
        return []
    labels = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points)).cluster_dbscan(CLUSTER_EPS, 4))
    masks = [labels == label for label in range(int(labels.max()) + 1)]
    return [m for m in masks if m.sum() >= POCKET_CLUSTER]


def _inside_clusters(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """The points of every cluster (``_clusters``) with a point inside ``outline`` (a cup's handle
    may be a cluster of its own)."""
    keep = np.zeros(len(points), dtype=bool)
    for members in _clusters(points):
        if bool(np.any(outside(outline, points[members, :2]) <= 0)):
            keep |= members
    return points[keep]
