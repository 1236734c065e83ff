"""Task models on keypoint frames (thesis 4.6.3): where on an object the fingers go for a task.

A model is learned from one labelled exemplar (index 0 of the class): its exposed
surface is sampled uniformly, the good points are labelled by the expert rules of
:mod:`.regions`, and for every keypoint frame (one at each end of every skeleton link,
:func:`perception.frames.link_frames`) the vectors from the frame's origin to the good
points, in spherical coordinates scaled by the link length S (Eq. 3), are fitted with a
Dirichlet-process Gaussian mixture by EM. At run time a surface point is scored by the
two frames of its nearest link: T = t_a · t_b in [0, 1], where
t_k = exp(min(0, log p_k − ref_k)) and ref_k is the :data:`REFERENCE_PERCENTILE` of log p_k
over the exemplar's good points, so the denser part of the labelled region scores 1.

Because the coordinates are relative to keypoint frames and scaled by S, a model
follows the object's pose and size; :func:`transferred` relabels a model's keypoints
so that it scores another class with a similar skeleton (a screwdriver's handle model
on a brush or a dustpan, thesis H2). Lengths are metres, angles radians.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import BayesianGaussianMixture
from threadpoolctl import threadpool_limits

from joinery.errors import PerceptionError

from ..evaluation import exposed_samples
from ..frames import KeypointFrame, link_frames
from ..objects import make_instance
from .regions import TRANSFER, Rule, region_mask, rules_for

log = logging.getLogger(__name__)

MAX_COMPONENTS = 8
"""Upper bound on the mixture components; the Dirichlet-process prior switches off the unused ones."""

FIT_POINTS = 1200
"""At most this many good points (a uniform subsample) are fitted per frame."""

REG_COVAR = 0.02
"""Added to every covariance's diagonal (ρ² and rad²): how far a new instance's region may stray from the
exemplar's. At 0.02 (σ ≈ 0.14) held-out instances score a mean T of 0.2–0.7 in their region and
under 0.04 outside; smaller values rank as well but score the region lower."""

REFERENCE_PERCENTILE = 60.0
"""Log-densities at or above this percentile of the exemplar's good points score t = 1."""


def to_spherical(vectors: np.ndarray, length: float) -> np.ndarray:
    """Spherical coordinates (N, 3) of vectors (N, 3) in a keypoint frame (Eq. 3): columns
    ρ = r / S (r = |v|, S the link length), θ = atan2(y, x) in (−π, π] about the frame's z
    axis from its x axis (the link) and φ = arccos(z / r) in [0, π] from z (φ = 0 at r = 0)."""
    vectors = np.asarray(vectors, dtype=float).reshape(-1, 3)
    if not length > 0:
        raise PerceptionError(f"spherical coordinates need a positive link length, got {length}")
    r = np.linalg.norm(vectors, axis=1)
    theta = np.arctan2(vectors[:, 1], vectors[:, 0])
    phi = np.arctan2(np.hypot(vectors[:, 0], vectors[:, 1]), vectors[:, 2])   # = arccos(z / r), exact at the poles
    return np.stack([r / length, theta, phi], axis=1)


def from_spherical(coordinates: np.ndarray, length: float) -> np.ndarray:
    """Vectors (N, 3) from (ρ, θ, φ) columns, the inverse of :func:`to_spherical`."""
    rho, theta, phi = np.asarray(coordinates, dtype=float).reshape(-1, 3).T
    r = rho * length
    return np.stack([r * np.sin(phi) * np.cos(theta), r * np.sin(phi) * np.sin(theta), r * np.cos(phi)], axis=1)


@dataclass(frozen=True)
class FrameModel:
    """The mixture of the frame at keypoint ``keypoint`` on link ``link`` (indices into the
    model's ``keypoint_names`` and ``links``) and its log-density reference level."""

    keypoint: int
    link: int
    mixture: BayesianGaussianMixture
    reference: float

    def suitability(self, coordinates: np.ndarray) -> np.ndarray:
        """t = exp(min(0, log p − reference)) in [0, 1] for spherical coordinates (N, 3)."""
        if len(coordinates) == 0:
            return np.zeros(0)
        return np.exp(np.minimum(0.0, self.mixture.score_samples(coordinates) - self.reference))


@dataclass(frozen=True)
class TaskModel:
    """A task model for ``object_class`` (whose keypoint order and links it uses), learned
    on the exemplar of ``source_class`` (the same class unless transferred)."""

    object_class: str
    task: str
    keypoint_names: tuple[str, ...]
    links: tuple[tuple[int, int], ...]
    frames: tuple[FrameModel, ...]
    source_class: str


def exemplar_labels(object_class: str, task: str, seed: int = 0, samples: int = 3000,
                    rules: Sequence[Rule] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The exemplar's exposed surface samples (N, 3, object frame) and their good-region mask (N,)."""
    rules = rules_for(object_class, task) if rules is None else tuple(rules)
    exemplar = make_instance(object_class, 0)
    points, _ = exposed_samples(exemplar.mesh, samples, np.random.default_rng(seed))
    good = region_mask(exemplar, task, points, rules=rules)
    return points, good


def _local(frame: KeypointFrame, points: np.ndarray) -> np.ndarray:
    """Spherical coordinates of points (N, 3, world) in the frame."""
    rotation, origin = frame.pose[:3, :3], frame.pose[:3, 3]
    return to_spherical((points - origin) @ rotation, frame.length)


def fit_task_model(object_class: str, task: str, seed: int = 0, samples: int = 3000, *,
                   rules: Sequence[Rule] | None = None) -> TaskModel:
    """Learn ``task`` for ``object_class`` from its labelled exemplar; deterministic for a seed.

    ``samples`` exposed surface points are drawn; ``rules`` replaces the class's rules from
    ``tasks.yaml``. An exemplar with no good point is a :class:`PerceptionError`.
    """
    start = time.perf_counter()
    exemplar = make_instance(object_class, 0)
    points, good = exemplar_labels(object_class, task, seed, samples, rules)
    if not good.any():
        raise PerceptionError(f"the {object_class} exemplar has no good points for task {task!r} "
                              f"among {len(points)} surface samples; check its rules")
    rng = np.random.default_rng(seed)
    chosen = points[good]
    if len(chosen) > FIT_POINTS:
        chosen = chosen[np.sort(rng.choice(len(chosen), FIT_POINTS, replace=False))]
    frames = []
    for frame in link_frames(exemplar.keypoints, exemplar.links, points):
        coordinates = _local(frame, chosen)
        mixture = BayesianGaussianMixture(n_components=min(MAX_COMPONENTS, len(chosen)), covariance_type="full",
                                          weight_concentration_prior_type="dirichlet_process",
                                          reg_covar=REG_COVAR, max_iter=200, random_state=seed)
        with warnings.catch_warnings(), threadpool_limits(1):   # tiny problems: threads only cost
            warnings.simplefilter("ignore", ConvergenceWarning)
            mixture.fit(coordinates)
        reference = float(np.percentile(mixture.score_samples(coordinates), REFERENCE_PERCENTILE))
        frames.append(FrameModel(frame.keypoint, frame.link, mixture, reference))
    log.info("task model %s/%s: %d of %d samples good, %d frames, %.2f s", object_class, task,
             int(good.sum()), len(points), len(frames), time.perf_counter() - start)
    return TaskModel(object_class, task, exemplar.keypoint_names, exemplar.links, tuple(frames), object_class)


def _segment_distances(points: np.ndarray, keypoints: np.ndarray, links: Sequence[tuple[int, int]]) -> np.ndarray:
    """Distance (N, L) from every point to every link segment."""
    a = keypoints[[i for i, _ in links]]
    b = keypoints[[j for _, j in links]]
    along = b - a
    fraction = np.einsum("nlk,lk->nl", points[:, None, :] - a[None], along) / np.einsum("lk,lk->l", along, along)
    closest = a[None] + np.clip(fraction, 0.0, 1.0)[..., None] * along[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def score(model: TaskModel, keypoints: np.ndarray, links: Sequence[tuple[int, int]], points: np.ndarray) -> np.ndarray:
    """Task suitability T (N,) in [0, 1] of points (N, 3).

    ``keypoints`` (K, 3) in the model's keypoint order and ``points`` share one frame (for a
    perceived object: ``perceived.keypoints`` and ``perceived.cloud.points``); ``links`` is the
    object's skeleton, which must hold every link of the model (in either direction). Each
    point is scored by the two frames of its nearest link; a point nearest a link the model
    lacks scores 0. The points also orient the frames of collinear skeletons.
    """
    keypoints = np.asarray(keypoints, dtype=float)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    links = tuple((int(i), int(j)) for i, j in links)
    if keypoints.shape != (len(model.keypoint_names), 3):
        raise PerceptionError(f"the {model.object_class}/{model.task} model needs {len(model.keypoint_names)} "
                              f"keypoints ({', '.join(model.keypoint_names)}), got shape {keypoints.shape}")
    position = {frozenset(link): index for index, link in enumerate(links)}
    missing = [model.links[f.link] for f in model.frames if frozenset(model.links[f.link]) not in position]
    if missing:
        raise PerceptionError(f"the skeleton {links} lacks the {model.object_class}/{model.task} model's "
                              f"links {sorted(set(missing))}")
    result = np.zeros(len(points))
    if len(points) == 0:
        return result
    frames = {(f.keypoint, f.link): f for f in link_frames(keypoints, links, points)}
    nearest = np.argmin(_segment_distances(points, keypoints, links), axis=1)
    chosen_by_link: dict[int, np.ndarray] = {}
    product: dict[int, np.ndarray] = {}
    for frame_model in model.frames:
        link = position[frozenset(model.links[frame_model.link])]
        if link not in chosen_by_link:
            chosen_by_link[link] = np.flatnonzero(nearest == link)
            product[link] = np.ones(len(chosen_by_link[link]))
        chosen = chosen_by_link[link]
        frame = frames[(frame_model.keypoint, link)]
        product[link] *= frame_model.suitability(_local(frame, points[chosen]))
    for link, chosen in chosen_by_link.items():
        result[chosen] = product[link]
    return result


def transferred(model: TaskModel, target_class: str) -> TaskModel:
    """The model relabelled for ``target_class`` by the ``transfer`` map of ``tasks.yaml``:
    its frames move to the target's keypoints and links, so :func:`score` takes the
    target's keypoints (in the target's order) and skeleton."""
    source = model.object_class
    names = TRANSFER.get(target_class, {}).get(source)
    if names is None:
        known = [f"{t}<-{s}" for t, sources in TRANSFER.items() for s in sources]
        raise PerceptionError(f"no transfer of {source} task models onto {target_class!r}; known: {', '.join(known)}")
    target = make_instance(target_class, 0)
    to_target = {}
    for target_name, source_name in names.items():
        if target_name not in target.keypoint_names or source_name not in model.keypoint_names:
            raise PerceptionError(f"transfer {target_class}<-{source}: {target_name}: {source_name} names an "
                                  f"unknown keypoint")
        to_target[model.keypoint_names.index(source_name)] = target.keypoint_names.index(target_name)
    target_links = {frozenset(link) for link in target.links}
    links = []
    for a, b in model.links:
        if a not in to_target or b not in to_target or frozenset((to_target[a], to_target[b])) not in target_links:
            raise PerceptionError(f"transfer {target_class}<-{source}: the {source} link "
                                  f"{model.keypoint_names[a]}-{model.keypoint_names[b]} "
                                  f"maps onto no {target_class} link")
        links.append((to_target[a], to_target[b]))
    frames = tuple(FrameModel(to_target[f.keypoint], f.link, f.mixture, f.reference) for f in model.frames)
    return TaskModel(target_class, model.task, target.keypoint_names, tuple(links), frames, model.source_class)
