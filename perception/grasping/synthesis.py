"""Grasp candidates by closing a URDF hand on the perceived cloud (thesis Algorithm 1).

For each sampled surface point, each eigengrasp and each roll about the contact
axis, the primary link's pad is placed on the point, pressing along −N; the hand
then closes along the eigengrasp, the base following so that the primary pad stays
on its point, until another touch link holds cloud points. A closed candidate is
kept when no other link of the hand is inside the cloud and the hand stays above
the table; it is scored with Eq. 4–8. The best candidate is refined locally: three
rounds of offsets of 5 mm and 15° (halved each round) to its point, roll and tilt.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from joinery.errors import PerceptionError
from joinery.se3 import Pose

from ..psdf import SurfaceCloud
from .grasp import Grasp, Placement
from .hand import Hand
from .scores import ScoreWeights, contact_angle_score, grasp_score, recovery_score, surface_variation, task_product

log = logging.getLogger(__name__)

PAD_TOLERANCE = 0.0015
"""How deep (m) cloud points may lie inside the primary link, whose pad rests on the surface."""

CLEARANCE = 0.0015
"""How far (m) the opened hand keeps from the cloud on its way in (the cloud is thinned)."""

RIM_RADIUS = 0.006
"""The neighbourhood (m) in which a point is judged to lie on the open rim of the cloud."""

UPWARD = 0.7
"""The least normal z of a surface whose open rim is taken to hide an upright wall."""


@dataclass(frozen=True)
class SynthesisSettings:
    """Surface samples (and how many fresh batches to draw while none gives a valid grasp),
    rolls about the contact axis, how samples are drawn (``uniform`` or
    ``task``: in proportion to the task score), the cloud's thinning for contact tests (m), contact
    depths along the pad towards the fingertip (m, so thin objects lying on the table can be held),
    the pad's stand-off from the surface (m),
    the lowest allowed hand height above the table (m), how much wider than at contact the
    hand may open for the approach (amplitudes, tried in turn: the first opening whose
    hand is clear of the cloud at the grasp pose and along ``approach`` metres back is
    kept) and the local refinement: rounds, first angle (degrees) and first offset (m)."""

    samples: int = 48
    batches: int = 3
    rolls: int = 8
    sampling: str = "task"
    spacing: float = 0.003
    depths: tuple[float, ...] = (0.0, 0.007)
    standoff: float = 0.001
    table_clearance: float = 0.003
    openings: tuple[float, ...] = (0.3, 0.15)
    approach: float = 0.10
    refine_rounds: int = 3
    refine_angle: float = 15.0
    refine_offset: float = 0.005


def contact_normals(points: np.ndarray, normals: np.ndarray, radius: float = RIM_RADIUS) -> np.ndarray:
    """The outward normal a finger meets at each point: the surface normal, except at the open
    rim of an upward-facing surface, where the unseen wall below (the side of a flat handle,
    which no camera sees) is taken to be upright and facing away from the seen surface.

    A point is on the rim when its neighbours within ``radius`` lie mostly to one side:
    their centroid is more than a quarter radius away in the tangent plane (a half disc's
    is 0.42 radius away, a full disc's at the centre).
    """
    neighbours = cKDTree(points).query_ball_point(points, radius)  # each point is its own neighbour
    counts = np.array([len(indices) for indices in neighbours])
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    centroids = np.add.reduceat(points[np.concatenate(neighbours)], starts, axis=0) / counts[:, None]
    away = points - centroids
    away -= np.einsum("ij,ij->i", away, normals)[:, None] * normals
    away[:, 2] = 0.0
    length = np.linalg.norm(away, axis=1)
    rim = (length > radius / 4) & (normals[:, 2] > UPWARD)
    result = normals.copy()
    result[rim] = away[rim] / length[rim, None]
    return result


@dataclass(frozen=True)
class Surface:
    """The cloud prepared for synthesis: points, the normals fingers meet there
    (:func:`contact_normals`), σ, surface variation, the task functions' scores per point
    (j, N) and a k-d tree."""

    points: np.ndarray
    normals: np.ndarray
    sigma: np.ndarray
    variation: np.ndarray
    task_scores: np.ndarray
    tree: cKDTree

    @staticmethod
    def of(cloud: SurfaceCloud, task_scores: np.ndarray | None = None, spacing: float = 0.003) -> Surface:
        """The cloud thinned to one point per ``spacing`` cube (surface variation and contact
        normals from the full cloud)."""
        if len(cloud) < 10:
            raise PerceptionError(f"the perceived cloud has {len(cloud)} points: nothing to grasp")
        scores = np.ones((0, len(cloud))) if task_scores is None else np.atleast_2d(task_scores)
        variation = surface_variation(cloud.points)
        normals = contact_normals(cloud.points, cloud.normals)
        _, keep = np.unique(np.floor(cloud.points / spacing).astype(np.int64), axis=0, return_index=True)
        keep = np.sort(keep)
        return Surface(cloud.points[keep], normals[keep], cloud.sigma[keep], variation[keep],
                       scores[:, keep], cKDTree(cloud.points[keep]))


def _rotation_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    return Rotation.align_vectors(b[None], a[None])[0].as_matrix()


def _about(axis: np.ndarray, angle: float) -> np.ndarray:
    return Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()


class Synthesiser:
    """Algorithm 1 for one hand on one prepared surface."""

    def __init__(self, hand: Hand, surface: Surface, weights: ScoreWeights, settings: SynthesisSettings):
        if settings.sampling not in ("uniform", "task"):
            raise PerceptionError(f"unknown sampling {settings.sampling!r}; known: uniform, task")
        self.hand, self.surface, self.weights, self.settings = hand, surface, weights, settings
        spec = hand.spec
        self._amplitudes = np.linspace(0.0, 1.0, spec.closing_steps)
        self._closing = []
        for eigengrasp in range(len(spec.eigengrasps)):
            q = hand.joint_positions(eigengrasp, self._amplitudes)
            poses = hand.link_poses_batch(q)
            pads = [hand.primary_contact(row) for row in q]
            pad_points = np.array([p for p, _ in pads])
            # keep the primary pad where it started: shift every link by the pad's own motion
            shift = pad_points[0] - pad_points
            for link in poses:
                poses[link] = poses[link].copy()
                poses[link][:, :3, 3] += shift
            self._closing.append((q, poses, pads[0], shift))
        self._spheres = [self._swept_spheres(poses) for _, poses, _, _ in self._closing]
        self._reach = hand.reach()

    def _swept_spheres(self, poses: dict[str, np.ndarray]) -> dict[str, tuple[np.ndarray, float]]:
        """Per collision link: the centres (S, 3) of its bounding sphere along the closing, in
        the placed hand's frame, and the sphere's radius."""
        spheres = {}
        for link in self.hand.collision_links:
            vertices = self.hand.link_vertices(link)
            middle = vertices.mean(axis=0)
            radius = float(np.max(np.linalg.norm(vertices - middle, axis=1)))
            centres = poses[link][:, :3, :3] @ middle + poses[link][:, :3, 3]
            spheres[link] = (centres, radius)
        return spheres

    def _near(self, link: str, eigengrasp: int, rotation: np.ndarray, origin: np.ndarray,
              steps: slice = slice(None)) -> np.ndarray:
        """Indices of cloud points that may be inside ``link`` at the given closing steps
        (within the sphere bounding its swept bounding spheres)."""
        centres, radius = self._spheres[eigengrasp][link]
        centres = centres[steps]
        middle = centres.mean(axis=0)
        reach = radius + float(np.max(np.linalg.norm(centres - middle, axis=1)))
        return np.asarray(self.surface.tree.query_ball_point(rotation @ middle + origin, reach), dtype=np.int64)

    def _first_touch(self, link: str, points: np.ndarray, poses: np.ndarray) -> tuple[int | None, np.ndarray | None]:
        """The first closing step at which ``link`` holds any of the points, and which ones:
        every fourth step first, then the steps just before the first hit."""
        coarse = np.arange(0, len(poses), 4)
        inside = self.hand.touching(link, points, poses[coarse])
        hit = np.flatnonzero(inside.any(axis=1))
        if not len(hit):
            return None, None
        last = coarse[hit[0]]
        fine = np.arange(max(last - 3, 0), last + 1)
        inside = self.hand.touching(link, points, poses[fine])
        first = int(np.flatnonzero(inside.any(axis=1))[0])
        return int(fine[first]), inside[first]

    def close(self, placement: Placement, eigengrasp: int) -> Grasp | None:
        """Place the primary pad, close along the eigengrasp, score; None without a valid contact."""
        s, hand, surface = self.settings, self.hand, self.surface
        q, poses, (pad, pad_normal), shift = self._closing[eigengrasp]
        rotation = _about(placement.normal, placement.roll) @ _rotation_onto(pad_normal, -placement.normal)
        target = placement.point + s.standoff * placement.normal
        origin = target - rotation @ (pad + placement.depth * hand.spec.approach)
        base = np.eye(4)
        base[:3, :3], base[:3, 3] = rotation, origin

        def local(indices: np.ndarray) -> np.ndarray:  # cloud points in the placed hand's frame
            return (surface.points[indices] - origin) @ rotation

        spec = hand.spec
        first_touches: dict[str, tuple[int, np.ndarray]] = {}   # link: (closing step, cloud indices touched)
        for link in spec.touch_links:
            if link == spec.primary_link:
                continue
            near = self._near(link, eigengrasp, rotation, origin)
            if len(near):
                first_step, inside = self._first_touch(link, local(near), poses[link])
                if first_step is not None:
                    first_touches[link] = (first_step, near[inside])
        if not first_touches:
            return None
        step = min(first for first, _ in first_touches.values())
        touching = {link: hits for link, (first, hits) in first_touches.items() if first == step}
        final = base.copy()
        final[:3, 3] += rotation @ shift[step]
        for link in hand.collision_links:
            margin = -PAD_TOLERANCE if link == spec.primary_link else 0.0
            if link in touching:
                continue
            near = self._near(link, eigengrasp, rotation, origin, slice(step, step + 1))
            if len(near) and hand.touching(link, local(near), poses[link][step:step + 1], margin=margin).any():
                return None
        if hand.lowest_z(final, q[step]) < s.table_clearance:
            return None
        opening = self._opening(final, eigengrasp, float(self._amplitudes[step]))
        if opening is None:
            return None
        primary = int(surface.tree.query(placement.point)[1])
        contacts: list[np.ndarray] = [placement.point]
        indices = [primary]
        pushes: list[np.ndarray] = [-placement.normal]
        normals: list[np.ndarray] = [surface.normals[primary]]
        for link, chosen in touching.items():
            point = surface.points[chosen].mean(axis=0)
            contacts.append(point)
            indices.append(int(chosen[np.argmin(np.linalg.norm(surface.points[chosen] - point, axis=1))]))
            normals.append(surface.normals[chosen].mean(axis=0))  # the patch the finger holds
            before = poses[link][max(step - 1, 0), :3, 3]
            after = poses[link][min(step + 1, len(q) - 1), :3, 3]
            pushes.append(rotation @ (after - before))
        contact_points, contact_indices, push_directions = np.array(contacts), np.array(indices), np.array(pushes)
        p1 = contact_angle_score(push_directions, np.array(normals))
        p2 = recovery_score(surface.sigma[contact_indices], surface.variation[contact_indices])
        p3 = task_product(surface.task_scores[:, contact_indices]) if len(surface.task_scores) else 0.0
        score = grasp_score(p1, p2, p3, self.weights)
        return Grasp(spec.name, Pose.from_matrix(final), eigengrasp, float(self._amplitudes[step]), opening, score,
                     p1, p2, p3, contact_points, contact_indices, push_directions, placement)

    def _opening(self, pose: np.ndarray, eigengrasp: int, amplitude: float) -> float | None:
        """The widest allowed opening with which the hand, its base at ``pose``, is clear of the
        cloud and the table at the grasp and along the approach; None if there is none."""
        s, hand = self.settings, self.hand
        rotation, origin = pose[:3, :3], pose[:3, 3]
        near = np.asarray(self.surface.tree.query_ball_point(origin, self._reach + s.approach), dtype=np.int64)
        local = (self.surface.points[near] - origin) @ rotation
        backs = np.array([0.0, 0.25, 0.5, 1.0]) * s.approach
        for wider in s.openings:
            opening = max(0.0, amplitude - wider)
            q = hand.joint_positions(eigengrasp, opening)
            if hand.lowest_z(pose, q) < s.table_clearance:
                continue
            poses = hand.link_poses(q)
            clear = all(not hand.touching(link, local + back * hand.spec.approach, poses[link][None],
                                          margin=CLEARANCE).any()
                        for link in hand.collision_links for back in backs)
            if clear:
                return opening
        return None

    def placements(self, rng: np.random.Generator, sampling: str) -> list[Placement]:
        """Sampled surface points (``uniform``, or in proportion to the ``task`` score), each with
        every roll and depth."""
        s, surface = self.settings, self.surface
        weights = None
        if sampling == "task" and len(surface.task_scores):
            weights = np.prod(surface.task_scores, axis=0)
            weights = weights / weights.sum() if weights.sum() > 0 else None
        count = min(s.samples, len(surface.points))
        chosen = rng.choice(len(surface.points), size=count, replace=False, p=weights)
        rolls = np.arange(s.rolls) * (2 * np.pi / s.rolls)
        return [Placement(surface.points[i], surface.normals[i], float(r), d)
                for i in chosen for r in rolls for d in s.depths]

    def candidates(self, rng: np.random.Generator) -> list[Grasp]:
        """Every valid candidate of the sampled placements and eigengrasps, best first; up to
        ``batches`` fresh samples are drawn while none is valid, the last of several uniformly
        (the task's favourite region may hold no grasp this hand can make)."""
        found: list[Grasp] = []
        for batch in range(self.settings.batches):
            last = batch > 0 and batch == self.settings.batches - 1
            sampling = "uniform" if last else self.settings.sampling
            found = [candidate for placement in self.placements(rng, sampling)
                     for eigengrasp in range(len(self.hand.spec.eigengrasps))
                     if (candidate := self.close(placement, eigengrasp)) is not None]
            if found:
                break
        return sorted(found, key=lambda c: -c.score)

    def refine(self, best: Grasp) -> Grasp:
        """Local optimisation: offset the point (snapped to the cloud), roll and tilt by the
        current step each way, keep the best, halve the steps."""
        s, surface = self.settings, self.surface
        angle, offset = np.radians(s.refine_angle), s.refine_offset
        for _ in range(s.refine_rounds):
            placement = best.placement
            if placement is None:
                raise PerceptionError("only a grasp found by synthesis (with its placement) can be refined")
            normal = placement.normal
            tangent = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
            tangent /= np.linalg.norm(tangent)
            bitangent = np.cross(normal, tangent)
            trials = []
            for direction in (tangent, -tangent, bitangent, -bitangent):
                index = int(surface.tree.query(placement.point + offset * direction)[1])
                trials.append(Placement(surface.points[index], surface.normals[index], placement.roll))
            trials += [replace(placement, roll=placement.roll + sign * angle) for sign in (-1, 1)]
            trials += [replace(placement, normal=_about(axis, sign * angle) @ normal)
                       for axis in (tangent, bitangent) for sign in (-1, 1)]
            for trial in trials:
                candidate = self.close(trial, best.eigengrasp)
                if candidate is not None and candidate.score > best.score:
                    best = candidate
            angle, offset = angle / 2, offset / 2
        return best


@dataclass(frozen=True)
class GraspPlan:
    """The refined best grasp, every candidate grasp found (best first) and the planning time (s)."""

    best: Grasp
    candidates: tuple[Grasp, ...]
    seconds: float


def plan_grasp(hand: Hand, cloud: SurfaceCloud, task_scores: np.ndarray | None, weights: ScoreWeights,
               settings: SynthesisSettings = SynthesisSettings(), seed: int = 0) -> GraspPlan:
    """Algorithm 1 on a perceived cloud with per-point task scores (j, N) (None: no task term),
    then local refinement of the best candidate."""
    start = time.perf_counter()
    synthesiser = Synthesiser(hand, Surface.of(cloud, task_scores, settings.spacing), weights, settings)
    found = synthesiser.candidates(np.random.default_rng(seed))
    if not found:
        tried = settings.batches * settings.samples * settings.rolls * len(settings.depths)
        raise PerceptionError(f"no valid grasp of the {hand.spec.name} hand among {tried} placements")
    best = synthesiser.refine(found[0])
    seconds = time.perf_counter() - start
    log.info("%d candidates, best %.3f (P1 %.2f, P2 %.2f, P3 %.2f) after refinement, %.2f s", len(found), best.score,
             best.contact, best.recovery, best.task, seconds)
    return GraspPlan(best, tuple(found), seconds)
