"""Training a keypoint network for one object class, deterministically for a seed.

:func:`train` renders the training crops once (kept in memory), then runs Adam on the
mean squared error of every stack's heatmaps (intermediate supervision) with cheap
colour and noise augmentation in tensor space. Torch's random state, thread count and
deterministic-algorithm flag are set for the run and restored afterwards, so the
same seed, settings and thread count give the same weights bit for bit.

The ``joinery train-keypoints`` command (``executive.perceive.train_command``) checks its
options, then trains, saves and evaluates each class on held-out instances.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path
from typing import cast

import numpy as np
import torch

from joinery.errors import PerceptionError
from joinery.perception.keypoints.model import TrainSettings

from .. import objects
from .data import Samples, training_samples
from .heatmaps import gaussians
from .model import TrainedModel, build_network, model_path

log = logging.getLogger(__name__)

WARMUP_STEPS = 50


def train(object_class: str, settings: TrainSettings = TrainSettings(), seed: int = 0) -> TrainedModel:
    """Render ``object_class``'s training crops and train a network on them."""
    if settings.steps < 1:
        raise PerceptionError(f"training needs at least one step, got {settings.steps}")
    start = time.perf_counter()
    keypoint_names = objects.make_instance(object_class, 0).keypoint_names
    rng = np.random.default_rng([seed, objects.OBJECT_CLASSES.index(object_class)])
    samples = training_samples(object_class, settings.instances, settings.views, settings.input_size,
                               settings.heatmap_size, rng)
    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(settings.threads)
    torch.use_deterministic_algorithms(True)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            network = build_network(len(keypoint_names), settings)
            losses = _optimise(network, samples, settings, rng)
            # torch documents Module.to(memory_format=...), but its overloads of Module.to lack that form
            network.to(memory_format=torch.contiguous_format)  # type: ignore[call-overload]
    finally:
        torch.set_num_threads(threads)
        torch.use_deterministic_algorithms(deterministic)
    network.eval()
    seconds = time.perf_counter() - start
    log.info("trained %s (%d keypoints, settings %s, seed %d): loss %.3g in %.0f s", object_class,
             len(keypoint_names), settings.key(), seed, losses[-1], seconds)
    return TrainedModel(object_class, keypoint_names, settings, seed, network, tuple(losses), seconds)


def _optimise(network: torch.nn.Module, samples: Samples, settings: TrainSettings,
              rng: np.random.Generator) -> list[float]:
    """Adam steps over shuffled epochs of ``samples``; the mean loss of every tenth of the run."""
    images = torch.from_numpy(samples.images).permute(0, 3, 1, 2).contiguous()
    masks = torch.from_numpy(samples.masks)[:, None]
    keypoints = torch.from_numpy(samples.keypoints)
    optimiser = torch.optim.Adam(network.parameters(), lr=settings.lr)
    schedule = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda step: _rate(step, settings.steps))
    # about a quarter faster on CPU; torch's overloads of Module.to lack its documented memory_format form
    network.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
    network.train()
    order = np.empty(0, dtype=np.int64)
    window = max(settings.steps // 10, 1)
    losses, running = [], []
    for step in range(settings.steps):
        if len(order) < settings.batch:
            order = np.concatenate([order, rng.permutation(len(images))])
        batch, order = order[:settings.batch], order[settings.batch:]
        index = torch.from_numpy(batch)
        x = _augment(images[index], masks[index], rng).contiguous(memory_format=torch.channels_last)
        target = gaussians(keypoints[index], samples.heatmap_size, settings.sigma)
        # a sum over one or more stacks: a tensor, never sum()'s start value 0
        loss = cast(torch.Tensor, sum(torch.mean((heat - target) ** 2) for heat in network(x)))
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        schedule.step()
        running.append(loss.item())
        if len(running) == window or step == settings.steps - 1:
            losses.append(float(np.mean(running)))
            running = []
            log.info("step %d/%d: loss %.4g", step + 1, settings.steps, losses[-1])
    return losses


def _rate(step: int, steps: int) -> float:
    """Learning-rate factor: linear warm-up, then cosine decay to 5 %."""
    if step < WARMUP_STEPS:
        return (step + 1) / WARMUP_STEPS
    progress = (step - WARMUP_STEPS) / max(steps - WARMUP_STEPS, 1)
    return 0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(progress, 1.0)))


def _augment(images: torch.Tensor, masks: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
    """uint8 crops (B, 3, S, S) → floats in [0, 1] with random brightness, per-channel gain
    and pixel noise on the object; the background stays black."""
    b = images.shape[0]
    gain = torch.from_numpy(rng.uniform(0.75, 1.25, (b, 1, 1, 1)) * rng.uniform(0.9, 1.1, (b, 3, 1, 1)))
    noise = torch.from_numpy(rng.normal(0, 1, images.shape) * rng.uniform(0, 0.03, (b, 1, 1, 1)))
    x = images.to(torch.float64) / 255 * gain + noise
    return (x.clamp(0, 1) * masks).to(torch.float32)


def load_or_train(object_class: str, settings: TrainSettings = TrainSettings(), seed: int = 0,
                  directory: Path | None = None) -> TrainedModel:
    """The stored model for (class, settings, seed) or, when there is none, a freshly trained
    and saved one."""
    path = model_path(object_class, settings, seed, directory)
    if path.is_file():
        log.info("loading keypoint model %s", path)
        return TrainedModel.load(path)
    log.info("no keypoint model %s: training %s (seed %d, %d steps)", path, object_class, seed, settings.steps)
    model = train(object_class, settings, seed)
    model.save(path)
    return model

