"""Identification: the class of one segmented tool from its perceived points.

**Representation** (:func:`describe`, pose-invariant by construction). The points (a
:class:`~joinery.perception.segmentation.Segment`'s, or any N x 3 world cloud of one
object) are reduced to one point per 2 mm voxel (the density of several views does not
count), put into the table's frame (height above the plane, two in-plane axes) and
rotated into the principal axes of their top-down footprint: u along the tool, v across.
u's sign is set so that the height-weighted mass lies on +u; v enters only as |v|. The
descriptor (:data:`FEATURES` numbers) holds length, width and height (cm) and their
ratios, a 12-bin profile along u (95th-percentile height, half-width, share of voxels),
a histogram of heights and the top-down fill ratio of the footprint. Nothing depends on
the tool's yaw or position on the table.

**Classifier** (:class:`Identifier`): a two-layer torch MLP (64 hidden units) on the
standardised descriptor, full-batch Adam, deterministic for a seed (and thread count).

**Training data** (:func:`training_descriptors`): the exemplar and family members
1..``instances`` of every class (``keypoints.data.training_indices``; never the held-out
indices ≥ 1000) on the table at random yaw and xy shift, seen by 1–3 D415 cameras at
random azimuth, elevation 40–75° and 0.4–0.55 m, ray cast at the D415's full resolution
(only the object's window is cast), D415 noise (``noise.add_noise``), measured
(``measurement.measure``), back-projected; points under 2.5 mm (the segmentation's
``min_height``) dropped, as segmentation drops them.

**Measured** (``IdentifierSettings()``, seed 0, two CPU threads: 450 training observations
rendered in 148 s, the MLP fitted in 1.5 s; ``evaluate()`` on held-out instances
1000..1009 of every class, 2 random table poses and 1–3 views each, seed 1, 120 observations):
accuracy 1.00, no confusion between any two classes (20/20 on the diagonal for every class).
These are single-object observations with the renderer's mask, not segments of cluttered
scenes; the segment path is tested on one two-tool scene.

Model files are ``torch.save`` of a plain dict (no pickled classes), named
``identifier-<settings hash>-s<seed>.pt`` in ``$JOINERY_MODELS``; :meth:`Identifier.load`
checks everything it reads and raises one ``ConfigError`` naming the file.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import re
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import torch
from annotated_types import Ge, Gt, MinLen

from joinery.errors import ConfigError, PerceptionError
from joinery.settings import kind, parse

from . import objects
from .camera import D415, Camera, orbit
from .keypoints.cropping import projected_window
from .keypoints.data import held_out_indices, training_indices
from .keypoints.model import models_directory
from .measurement import measure
from .noise import add_noise
from .render import Scene, render
from .segmentation import Segment

log = logging.getLogger(__name__)

FORMAT = 1
"""Bumped whenever the descriptor, the rendering or the network change."""
BINS = 12
"""Bins of the profile along the tool's long axis."""
HEIGHT_EDGES_MM = (2.5, 6.0, 12.0, 25.0, 50.0, 80.0, math.inf)
FEATURES = 6 + 3 * BINS + (len(HEIGHT_EDGES_MM) - 1) + 1
VOXEL = 0.002
MIN_HEIGHT = 0.0025


@dataclass(frozen=True)
class IdentifierSettings:
    """``instances`` family members (plus the exemplar) of every class, ``placements`` random
    table poses of each; an MLP of ``hidden`` units trained ``steps`` full-batch Adam steps at
    ``lr`` with weight decay ``decay``; ``threads`` torch threads (not part of the file name)."""

    instances: Annotated[int, Ge(0)] = 24
    placements: Annotated[int, Gt(0)] = 3
    hidden: Annotated[int, Gt(0)] = 64
    steps: Annotated[int, Gt(0)] = 600
    lr: Annotated[float, Gt(0)] = 1e-2
    decay: Annotated[float, Ge(0)] = 1e-4
    threads: Annotated[int, Gt(0)] = 2

    def key(self) -> str:
        values = {name: value for name, value in asdict(self).items() if name != "threads"}
        return hashlib.sha1(repr((FORMAT, sorted(values.items()))).encode()).hexdigest()[:8]


def describe(points: np.ndarray | Segment, normal: Sequence[float] = (0.0, 0.0, 1.0), offset: float = 0.0,
             ) -> np.ndarray:
    """The pose-invariant descriptor (FEATURES,) of one object's world points (N, 3), metres,
    on the table ``normal · p + offset = 0`` (module docstring)."""
    cloud = np.asarray(points.points if isinstance(points, Segment) else points, dtype=float)
    if cloud.ndim != 2 or cloud.shape[1] != 3 or not np.all(np.isfinite(cloud)):
        raise PerceptionError(f"identification needs finite N x 3 points, got shape {cloud.shape}")
    up = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    cloud = cloud[cloud @ up + offset > MIN_HEIGHT]
    if len(cloud) == 0:
        raise PerceptionError("identification: no point of the object stands above the table")
    _, first = np.unique(np.floor(cloud / VOXEL).astype(np.int64), axis=0, return_index=True)
    cloud = cloud[np.sort(first)]
    if len(cloud) < 10:
        raise PerceptionError(f"identification: the object has only {len(cloud)} voxels above the table")
    h = cloud @ up + offset
    e1 = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    flat = np.stack([cloud @ e1, cloud @ np.cross(up, e1)], axis=1)
    flat -= flat.mean(axis=0)
    axes = np.linalg.svd(flat, full_matrices=False)[2]
    u, v = flat @ axes[0], np.abs(flat @ axes[1])
    if float(np.sum(h * u)) < 0:
        u = -u
    low, high = np.percentile(u, [1.0, 99.0])
    length, width, height = high - low, 2 * np.percentile(v, 98.0), np.percentile(h, 99.0)
    slot = np.clip(((u - low) / max(length, 1e-6) * BINS).astype(int), 0, BINS - 1)
    profile = np.zeros((3, BINS))
    for b in range(BINS):
        inside = slot == b
        if inside.any():
            profile[:, b] = (np.percentile(h[inside], 95.0) * 100, np.percentile(v[inside], 95.0) * 100,
                             inside.mean() * BINS)
    heights = np.histogram(h * 1000.0, bins=HEIGHT_EDGES_MM)[0] / len(h)
    cells = np.unique(np.floor(np.stack([u, flat @ axes[1]], axis=1) / 0.004).astype(np.int64), axis=0)
    fill = len(cells) * 0.004 ** 2 / max(length * width, 1e-6)
    return np.concatenate([[length * 100, width * 100, height * 100, width / max(length, 1e-6),
                            height / max(length, 1e-6), math.log(len(cloud))],
                           profile.reshape(-1), heights, [fill]]).astype(np.float32)


def observe(instance: objects.ObjectInstance, rng: np.random.Generator, views: int | None = None) -> np.ndarray:
    """Measured world points (N, 3) of ``instance`` at a random table pose seen by 1–3 (or
    ``views``) noisy D415 cameras, points under the segmentation's 2.5 mm dropped."""
    yaw = rng.uniform(0, 2 * math.pi)
    pose = np.eye(4)
    pose[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    pose[:2, 3] = rng.uniform(-0.05, 0.05, 2)
    scene = Scene(instance.mesh, pose, instance.colours)
    target = scene.mesh.vertices.mean(axis=0) * np.array([1.0, 1.0, 0.0])
    count = int(rng.integers(1, 4)) if views is None else views
    points = []
    start = rng.uniform(0, 360)
    for i in range(count):
        eye = orbit(target, rng.uniform(0.4, 0.55) * max(1.0, instance.mesh.diagonal() / 0.25),
                    start + 360.0 * i / count + rng.uniform(-30, 30), rng.uniform(40.0, 75.0))
        full = Camera(D415, eye)
        window = projected_window(full, scene.mesh.vertices, margin=1.05)
        side = max(8, int(math.ceil(window.side)))
        camera = full.with_intrinsics(D415.cropped(window.left, window.top, side, side))
        view = add_noise(render(scene, camera), rng)
        if not (view.mask & (view.depth > 0)).any():
            continue
        measured = measure(view)
        keep = measured.depth > 0
        points.append(camera.back_project(measured.depth)[keep])
    cloud = np.concatenate(points) if points else np.zeros((0, 3))
    return cloud[cloud[:, 2] > MIN_HEIGHT]


def training_descriptors(settings: IdentifierSettings, seed: int, indices: Sequence[int] | None = None,
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Descriptors (N, FEATURES) and class numbers (N,) of ``settings.placements`` observations
    of every class's ``indices`` (default: the training instances), seeded."""
    chosen = training_indices(settings.instances) if indices is None else list(indices)
    if indices is None and chosen[-1] >= held_out_indices(1)[0]:
        raise PerceptionError(f"{settings.instances} training instances reach the held-out ones (from "
                              f"{held_out_indices(1)[0]})")
    rng = np.random.default_rng(seed)
    features, labels = [], []
    for number, object_class in enumerate(objects.OBJECT_CLASSES):
        for index in chosen:
            instance = objects.make_instance(object_class, index)
            for _ in range(settings.placements):
                cloud = observe(instance, rng)
                if len(cloud) >= 30:
                    features.append(describe(cloud))
                    labels.append(number)
    return np.stack(features), np.array(labels, dtype=np.int64)


def _network(hidden: int) -> torch.nn.Sequential:
    return torch.nn.Sequential(torch.nn.Linear(FEATURES, hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, hidden),
                               torch.nn.ReLU(), torch.nn.Linear(hidden, len(objects.OBJECT_CLASSES)))


@dataclass(frozen=True)
class Identification:
    """The most probable class, its probability and every class's probability (by name)."""

    object_class: str
    probability: float
    probabilities: dict[str, float]


@dataclass(frozen=True)
class Identifier:
    """A trained classifier: settings, seed, descriptor standardisation (mean, scale), network."""

    settings: IdentifierSettings
    seed: int
    mean: np.ndarray
    scale: np.ndarray
    network: torch.nn.Module
    seconds: float = 0.0

    def probabilities(self, descriptors: np.ndarray) -> np.ndarray:
        """Class probabilities (N, classes) of descriptors (N, FEATURES)."""
        x = torch.from_numpy(((np.asarray(descriptors, dtype=np.float32) - self.mean) / self.scale).astype(np.float32))
        with torch.no_grad():
            return torch.softmax(self.network(x), dim=1).numpy()

    def identify(self, points: np.ndarray | Segment, normal: Sequence[float] = (0.0, 0.0, 1.0),
                 offset: float = 0.0) -> Identification:
        """The class of one object's world points (or segment) on the table ``normal · p + offset = 0``."""
        p = self.probabilities(describe(points, normal, offset)[None])[0]
        best = int(np.argmax(p))
        return Identification(objects.OBJECT_CLASSES[best], float(p[best]),
                              {c: float(q) for c, q in zip(objects.OBJECT_CLASSES, p, strict=True)})

    def save(self, path: Path) -> Path:
        """Write the model file through a temporary file and a rename."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
        torch.save({"format": FORMAT, "classes": list(objects.OBJECT_CLASSES), "settings": asdict(self.settings),
                    "seed": self.seed, "seconds": self.seconds, "mean": torch.from_numpy(self.mean),
                    "scale": torch.from_numpy(self.scale), "state": self.network.state_dict()}, partial)
        partial.replace(path)
        return path

    @staticmethod
    def load(path: Path) -> Identifier:
        """The identifier saved at ``path``; one ``ConfigError`` naming the file and every problem."""
        path = Path(path)
        stored = _read(path)
        tensors = {key: stored.pop(key, None) for key in ("mean", "scale", "state")}
        problems: list[str] = []
        try:
            data: _IdentifierFile | None = parse(_IdentifierFile, stored, str(path))
        except ConfigError as error:
            data, problems = None, error.problems
        if data is not None and tuple(data.classes) != objects.OBJECT_CLASSES:
            problems.append(f"key classes: {list(data.classes)}, not {list(objects.OBJECT_CLASSES)}")
        for key in ("mean", "scale"):
            value = tensors[key]
            if not isinstance(value, torch.Tensor) or tuple(value.shape) != (FEATURES,) \
                    or not bool(torch.isfinite(value).all()):
                problems.append(f"key {key}: expected {FEATURES} finite numbers, found {kind(value)}")
        network = None
        if data is not None:
            network = _network(data.settings.hidden)
            expected, state = network.state_dict(), tensors["state"]
            if not isinstance(state, dict) or set(state) != set(expected) or any(
                    not isinstance(state[k], torch.Tensor) or state[k].shape != expected[k].shape
                    or not bool(torch.isfinite(state[k]).all()) for k in expected):
                problems.append(f"key state: not the finite weights of a {data.settings.hidden}-unit identifier "
                                f"network (expected {', '.join(sorted(expected))})")
        if problems or data is None or network is None:
            raise ConfigError(str(path), problems)
        network.load_state_dict(tensors["state"])
        network.eval()
        return Identifier(data.settings, data.seed, tensors["mean"].numpy(), tensors["scale"].numpy(), network,
                          data.seconds)


@dataclass(frozen=True)
class _IdentifierFile:
    format: int
    classes: Annotated[tuple[str, ...], MinLen(1)]
    settings: IdentifierSettings
    seed: Annotated[int, Ge(0)]
    seconds: Annotated[float, Ge(0)] = 0.0


def _read(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise ConfigError(str(path), ["is a directory, not an identifier model file" if path.is_dir()
                                      else "file not found"])
    try:
        stored = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises what its unpickler meets
        text = re.sub(r"\x1b\[[0-9;]*m", "", str(error)).strip().splitlines() or [""]
        raise ConfigError(str(path), [f"not an identifier model file: torch cannot read it as weights only "
                                      f"({type(error).__name__}: {text[0][:160]})"]) from error
    if not isinstance(stored, dict):
        raise ConfigError(str(path), [f"not an identifier model file: expected a mapping, found {kind(stored)}"])
    if stored.get("format") != FORMAT:
        raise ConfigError(str(path), [f"key format: expected identifier model format {FORMAT}, found "
                                      f"{stored.get('format')!r} (delete the file to train it again)"])
    return dict(stored)


def train(settings: IdentifierSettings = IdentifierSettings(), seed: int = 0) -> Identifier:
    """Render the training descriptors and fit the MLP, deterministically for ``seed`` (and threads)."""
    start = time.perf_counter()
    features, labels = training_descriptors(settings, seed)
    rendered = time.perf_counter() - start
    mean = features.mean(axis=0)
    scale = np.maximum(features.std(axis=0), 1e-3).astype(np.float32)
    threads = torch.get_num_threads()
    torch.set_num_threads(settings.threads)
    try:
        generator = torch.Generator().manual_seed(seed)
        network = _network(settings.hidden)
        with torch.no_grad():
            for parameter in network.parameters():
                parameter.copy_(torch.randn(parameter.shape, generator=generator) * (
                    math.sqrt(2.0 / parameter.shape[-1]) if parameter.ndim == 2 else 0.0))
        x = torch.from_numpy((features - mean) / scale)
        y = torch.from_numpy(labels)
        optimiser = torch.optim.Adam(network.parameters(), lr=settings.lr, weight_decay=settings.decay)
        for _ in range(settings.steps):
            optimiser.zero_grad()
            loss = torch.nn.functional.cross_entropy(network(x), y)
            loss.backward()
            optimiser.step()
    finally:
        torch.set_num_threads(threads)
    network.eval()
    seconds = time.perf_counter() - start
    log.info("identifier: %d samples rendered in %.1f s, trained %d steps, loss %.4f, %.1f s in all",
             len(labels), rendered, settings.steps, loss.item(), seconds)
    return Identifier(settings, seed, mean.astype(np.float32), scale, network, seconds)


def model_path(settings: IdentifierSettings, seed: int, directory: Path | None = None) -> Path:
    return Path(directory or models_directory()) / f"identifier-{settings.key()}-s{seed}.pt"


def load_or_train(settings: IdentifierSettings = IdentifierSettings(), seed: int = 0,
                  directory: Path | None = None) -> Identifier:
    """The stored identifier for (settings, seed) or a freshly trained and saved one; a stored
    file that does not load is a ``ConfigError`` naming it (never trained over)."""
    path = model_path(settings, seed, directory)
    if path.is_file():
        return Identifier.load(path)
    identifier = train(settings, seed)
    identifier.save(path)
    return identifier


@dataclass(frozen=True)
class Evaluation:
    """Held-out accuracy and the confusion matrix (rows: true class, columns: identified)."""

    accuracy: float
    confusion: np.ndarray

    def confused(self) -> list[tuple[str, str, int]]:
        """(true, identified, count) of every off-diagonal cell."""
        return [(objects.OBJECT_CLASSES[i], objects.OBJECT_CLASSES[j], int(self.confusion[i, j]))
                for i, j in zip(*np.nonzero(self.confusion), strict=True) if i != j]


def evaluate(identifier: Identifier, instances: int = 10, placements: int = 2, seed: int = 1) -> Evaluation:
    """Accuracy on held-out instances 1000..(1000 + instances - 1) of every class at seeded random poses."""
    settings = IdentifierSettings(instances=0, placements=placements)
    features, labels = training_descriptors(settings, seed, held_out_indices(instances))
    predicted = np.argmax(identifier.probabilities(features), axis=1)
    size = len(objects.OBJECT_CLASSES)
    confusion = np.zeros((size, size), dtype=np.int64)
    np.add.at(confusion, (labels, predicted), 1)
    return Evaluation(float(np.mean(predicted == labels)), confusion)
