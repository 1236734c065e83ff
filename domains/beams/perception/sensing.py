"""Where the beams and pegs are, as the cell's cameras see them: one estimate per thing, tracked.

After every action the executive observes; :class:`CameraPoses` then takes a view from
each of the cell's cameras (``domains.beams.camera``), gathers each thing's points from
all views, and registers the thing's model against them from where it believes the
thing is: its last estimate; for a thing the hand took hold of since, that estimate
carried along with the hand from the grasp to where the hand is now or let it go
(``Gripper.handled``: the robot knows its hand's motions); at the start, the input
location the task presents it at; when the thing's points lie away from all that (it
fell), from their centre. Beams are registered in 6 DoF (``perception.registration.register``),
pegs upright in position only (``register_upright``), along the directions the view
tells (``PoseEstimate.told``). A thing the cameras do not see (occluded by the arm,
say: fewer than ``MIN_POINTS`` points, a fit below ``MIN_FITNESS``, or one that slid
more than twice ``MAX_DISTANCE`` from where it started) keeps its believed pose.

For evaluation only, every estimate is compared with the simulation's truth
(``errors``); nothing the observer decides reads it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.planning.task import BeamTask
from joinery.perception.registration import MIN_POINTS, ModelCloud, PoseEstimate, register, register_upright
from joinery.se3 import Pose, pose_error
from joinery.skills.sim.motion import interpolate

from .camera import CellCameras
from .camera_placements import CAMERAS, Placements

log = logging.getLogger(__name__)

SPACING = 0.003
"""Spacing (m) of the model clouds' points."""
MAX_DISTANCE = 0.02
"""Farthest (m) an observed point may lie from the believed surface to be matched at first."""
MIN_FITNESS = 0.6
"""A fit matching fewer of the observed points than this is not trusted."""
MAX_SIGMA = 0.001
"""Nor one whose position is less well known than this (m, standard deviation): a handful of
points at the edge of the arm's shadow."""
SAME = 0.0015
"""A new estimate this close (m) to the belief of a thing that was not in the hand is the thing
seen again where it was: the two are averaged (up to ``MEMORY`` views)."""
MEMORY = 8
FALLEN = 0.02
"""A thing just let go that a view puts this far (m) from where the hand let it go fell there."""
UNTOLD = 1e-3
"""A direction whose information is below this share of the best-told one's counts as untold:
dividing by it would throw the belief far along it."""


@dataclass
class EstimateErrors:
    """Errors of every estimate against the truth: position (m) and angle (rad) lists per kind."""

    beams: list[tuple[float, float]] = field(default_factory=list)
    pegs: list[float] = field(default_factory=list)
    unseen: int = 0

    def summary(self) -> dict[str, float | int]:
        """Medians and 95th percentiles (mm, degrees), and the count of unseen things."""
        out: dict[str, float | int] = {"estimates": len(self.beams) + len(self.pegs), "unseen": self.unseen}
        if self.beams:
            position, angle = (np.array(column) for column in zip(*self.beams, strict=True))
            out |= {"beam_position_mm_median": 1000 * float(np.median(position)),
                    "beam_position_mm_p95": 1000 * float(np.percentile(position, 95)),
                    "beam_angle_deg_median": float(np.degrees(np.median(angle))),
                    "beam_angle_deg_p95": float(np.degrees(np.percentile(angle, 95)))}
        if self.pegs:
            out |= {"peg_position_mm_median": 1000 * float(np.median(self.pegs)),
                    "peg_position_mm_p95": 1000 * float(np.percentile(self.pegs, 95))}
        return {k: round(v, 3) if isinstance(v, float) else v for k, v in out.items()}


class CameraPoses:
    """The camera observer's estimates of one world's beams and pegs (see the module docstring)."""

    def __init__(self, task: BeamTask, seed: int, cameras: Placements = CAMERAS):
        self.task = task
        self.cameras = CellCameras(task, cameras)
        self.rng = np.random.default_rng([seed, 2])
        models = np.random.default_rng(0)
        self.models = {name: ModelCloud.of(self.cameras.meshes[name], SPACING, models) for name in self.cameras.things}
        graph = task.graph
        self.believed: dict[str, Pose] = {t: graph.object_poses[(t, graph.owned(t, LocationKind.INPUT))]
                                          for t in self.cameras.things}
        self.errors = EstimateErrors()
        self._elsewhere: dict[str, Pose] = {}
        """A thing's last view away from its belief, not yet confirmed."""
        self._views: dict[str, int] = {}
        """Views averaged into each belief's orientation since the thing last moved."""
        self._information: dict[str, np.ndarray] = {}
        """Each belief's position information (3x3, world axes), fading by 1/MEMORY a view."""
        self._handled = 0
        """Entries of ``Gripper.handled`` already followed."""
        self._grasp: tuple[str, Pose, int] | None = None
        """The thing in the hand at the last observation, its pose in the gripper's frame and the
        views averaged into that (0: carried from the belief it was picked up with)."""

    def poses(self, world: SimWorld) -> dict[str, Pose]:
        """Every beam's and peg's pose as estimated now."""
        gripper, held = world.gripper_pose(), world.held()
        moved = self._follow_hand(world, gripper, held)
        views = self.cameras.capture(world, self.rng)
        pegs = set(self.task.assembly.pegs)
        for index, name in enumerate(self.cameras.things):
            points = np.concatenate([view.points(index) for view in views])
            fit = register_upright if name in pegs else register
            initial = _relocated(self.models[name], points, self.believed[name])
            estimate = fit(self.models[name], points, initial.matrix(), MAX_DISTANCE)
            if estimate is None or estimate.fitness < MIN_FITNESS or estimate.position_sigma > MAX_SIGMA or \
                    float(np.linalg.norm(estimate.pose[:3, 3] - initial.position)) > 2 * MAX_DISTANCE:
                self.errors.unseen += 1
                continue
            seen = _where_told(estimate, self.believed[name])
            if name == held:
                self.believed[name] = self._in_hand(name, gripper, seen)
            else:
                self.believed[name] = self._fused(name, seen, estimate.information, moved=name in moved)
            self._score(name, world, name in pegs)
        return dict(self.believed)

    def _follow_hand(self, world: SimWorld, gripper: Pose, held: str | None) -> set[str]:
        """Carry the beliefs of what the hand took hold of since the last observation along with
        it (``Gripper.handled``, ``grasped_at``: the robot knows where its hand was); the things
        let go since, by name."""
        let_go = set()
        for handling in world.gripper.handled[self._handled:]:
            name = handling.name
            if self._grasp is not None and self._grasp[0] == name:  # in the hand at the last observation
                self.believed[name] = handling.released_at @ self._grasp[1]
                self._grasp = None
            else:
                self.believed[name] = handling.released_at @ handling.grasped_at.inverse() @ self.believed[name]
            let_go.add(name)
        self._handled = len(world.gripper.handled)
        grasped_at = world.gripper.grasped_at
        if held is not None and grasped_at is not None:
            if self._grasp is None or self._grasp[0] != held:  # taken hold of since
                self._grasp = (held, grasped_at.inverse() @ self.believed[held], 0)
            self.believed[held] = gripper @ self._grasp[1]
        return let_go

    def _in_hand(self, name: str, gripper: Pose, seen: Pose) -> Pose:
        """The belief of the thing in the hand: its pose in the gripper's frame is the same in
        every view while it is held, so it is the running mean of those views (up to ``MEMORY``)."""
        offset = gripper.inverse() @ seen
        if self._grasp is None or self._grasp[0] != name:
            self._grasp = (name, offset, 0)
        views = min(self._grasp[2] + 1, MEMORY)
        self._grasp = (name, interpolate(self._grasp[1], offset, 1.0 / views), views)
        return gripper @ self._grasp[1]

    def _fused(self, name: str, seen: Pose, information: np.ndarray, moved: bool) -> Pose:
        """The belief after a view of ``name``.

        A thing just let go starts afresh from the view, unless the view puts it more than
        ``SAME`` from where the hand let it go (the arm still hides most of it) but less than
        ``FALLEN`` (farther, it fell or slipped: the view is right). Otherwise the view's position is fused with the
        belief in information form, so a direction the view cannot tell (along a beam
        whose ends are hidden in the assembly) keeps the belief, and the orientation is
        the running mean of the views since the thing last moved. A thing that was not
        handled but is seen elsewhere (by more than ``SAME`` in the directions the view
        tells, or so that fusing the view would move the belief by more than ``SAME``) is
        believed there once two views in a row agree: one view at the edge of the arm's
        shadow can be a millimetre or two off, and a sliver of a peg tells a direction the
        belief knows little of, into which the fusion would put the whole disagreement.
        """
        believed = self.believed[name]
        if moved:
            told = _told(seen, believed, information)
            if told <= SAME or told > FALLEN:
                return self._restart(name, seen, information)
            self._restart(name, believed, np.zeros((3, 3)))  # the hand knows better than a sliver
            self._elsewhere[name] = seen
            return believed
        prior = self._information.get(name, np.zeros((3, 3))) * (1 - 1 / MEMORY)
        total = prior + information
        step = np.linalg.pinv(total, rcond=UNTOLD, hermitian=True) @ (information @ (seen.position - believed.position))
        if _told(seen, believed, information) > SAME or float(np.linalg.norm(step)) > SAME:
            before = self._elsewhere.pop(name, None)
            if before is None or _told(seen, before, information) > SAME:
                self._elsewhere[name] = seen
                return believed
            return self._restart(name, interpolate(before, seen, 0.5), 2 * information)
        self._elsewhere.pop(name, None)
        self._information[name] = total
        views = self._views[name] = min(self._views.get(name, 1) + 1, MEMORY)
        turned = interpolate(believed, seen, 1.0 / views)
        return Pose.from_rotation(turned.rotation_matrix, believed.position + step)  # nothing along the untold

    def _restart(self, name: str, pose: Pose, information: np.ndarray) -> Pose:
        self._views[name], self._information[name] = 1, information
        self._elsewhere.pop(name, None)
        return pose

    def _score(self, name: str, world: SimWorld, peg: bool) -> None:
        truth = world.pose(name)
        if peg:
            self.errors.pegs.append(float(np.linalg.norm(self.believed[name].position - truth.position)))
        else:
            self.errors.beams.append(pose_error(self.believed[name], truth))


def _relocated(model: ModelCloud, points: np.ndarray, believed: Pose) -> Pose:
    """Where to start the fit: the belief, or, when the thing's points lie away from the believed
    surface (by a median of more than ``MAX_DISTANCE``: it fell, it slipped), the belief moved so
    that the model's centre lies at the points' centre (the believed orientation kept)."""
    if len(points) < MIN_POINTS:
        return believed
    sample = points[:: max(1, len(points) // 200)]
    local = (sample - believed.position) @ believed.rotation_matrix
    distance, _ = model.tree.query(local)
    if float(np.median(distance)) <= MAX_DISTANCE:
        return believed
    centre = believed.position + believed.rotation_matrix @ model.centre
    return Pose.from_rotation(believed.rotation_matrix, believed.position + points.mean(axis=0) - centre)


def _where_told(estimate: PoseEstimate, believed: Pose) -> Pose:
    """The estimate's pose, but where ``believed`` is along the directions the fit cannot tell
    (``PoseEstimate.told``): there the registration slides freely."""
    seen = Pose.from_matrix(estimate.pose)
    return Pose.from_rotation(seen.rotation_matrix,
                              believed.position + estimate.told @ (seen.position - believed.position))


def _told(seen: Pose, believed: Pose, information: np.ndarray) -> float:
    """How far a view puts a thing from a belief (m): the offset beyond two standard deviations
    along each direction the view tells (``information``), a degree counted as a millimetre."""
    _, angle = pose_error(seen, believed)
    values, vectors = np.linalg.eigh(information)
    known = values > UNTOLD * max(values.max(), 1e-12)
    along = vectors[:, known].T @ (seen.position - believed.position)
    beyond = np.maximum(np.abs(along) - 2 / np.sqrt(values[known]), 0.0)
    return float(np.linalg.norm(beyond)) + 0.001 * float(np.degrees(angle))
