"""What a run leaves for people to look at: a GIF of the world and completion plots.

The plots follow thesis Fig. 26: the percentage of the goal assembly's connections
fastened, as a step function of time in seconds. Matplotlib is used through its
object-oriented Agg canvas only, so nothing opens a window and no global backend is set.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

log = logging.getLogger(__name__)

Samples = Sequence[tuple[float, float]]
"""(seconds, completion 0..1) pairs in time order; completion holds until the next sample."""


def write_gif(frames: Sequence[np.ndarray | Image.Image], path: Path, seconds_per_frame: float) -> Path:
    """Write frames (RGB arrays, uint8 H×W×3, or Pillow images; all one size) as a looping GIF.

    ``seconds_per_frame`` is playback time per frame (GIF stores hundredths of a second).
    Pillow merges identical consecutive frames into one that lasts as long as both.
    """
    if not frames:
        raise ValueError(f"{path}: no frames to write")
    if seconds_per_frame <= 0:
        raise ValueError(f"{path}: seconds_per_frame must be positive, got {seconds_per_frame}")
    images = [_image(frame, i, path) for i, frame in enumerate(frames)]
    size = images[0].size
    for i, image in enumerate(images):
        if image.size != size:
            raise ValueError(f"{path}: frame {i} is {image.size[0]}x{image.size[1]}, expected {size[0]}x{size[1]}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(10, round(seconds_per_frame * 1000)), loop=0)
    log.info("%s: %d frames of %dx%d", path, len(images), *size)
    return path


def _image(frame: np.ndarray | Image.Image, index: int, path: Path) -> Image.Image:
    if isinstance(frame, Image.Image):
        return frame
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(f"{path}: frame {index} is {frame.dtype} {frame.shape}, expected uint8 HxWx3 RGB")
    return Image.fromarray(np.ascontiguousarray(frame))


def _check(samples: Samples, what: str) -> tuple[np.ndarray, np.ndarray]:
    if not samples:
        raise ValueError(f"{what}: no completion samples")
    t, c = (np.asarray(column, dtype=float) for column in zip(*samples, strict=True))
    if np.any(np.diff(t) < 0):
        raise ValueError(f"{what}: sample times are not in order")
    if np.any((c < 0) | (c > 1)):
        raise ValueError(f"{what}: completion outside 0..1")
    return t, c


def _figure(title: str, xlabel: str) -> tuple[Figure, Axes]:
    figure = Figure(figsize=(6.4, 4.0), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    axes.set(title=title, xlabel=xlabel, ylabel="completion (%)", ylim=(-2, 102))
    axes.grid(True, alpha=0.3)
    return figure, axes


def plot_completion(samples: Samples, path: Path, title: str, xlabel: str = "time (s)") -> Path:
    """Write a PNG step plot of one run's completion against time."""
    path = Path(path)
    t, c = _check(samples, str(path))
    figure, axes = _figure(title, xlabel)
    axes.step(t, 100 * c, where="post", color="C0")
    axes.set_xlim(left=min(0.0, t[0]))
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path


def plot_repeats(runs: Sequence[Samples], path: Path, title: str, xlabel: str = "time (s)") -> Path:
    """Write a PNG of repeated runs as thesis Fig. 26: their average, the best run, ± one standard deviation.

    Each run holds its last completion after it ends; the best run is the one that completes
    most, and soonest among equals.
    """
    path = Path(path)
    checked = [_check(samples, f"{path} run {i}") for i, samples in enumerate(runs)]
    if not checked:
        raise ValueError(f"{path}: no runs")
    grid = np.unique(np.concatenate([t for t, _ in checked]))
    values = np.array([c[np.clip(np.searchsorted(t, grid, side="right") - 1, 0, None)] * (grid >= t[0])
                       for t, c in checked])
    mean, std = values.mean(axis=0), values.std(axis=0)
    best = min(range(len(checked)), key=lambda i: (-checked[i][1][-1], checked[i][0][-1]))
    figure, axes = _figure(title, xlabel)
    axes.fill_between(grid, 100 * np.clip(mean - std, 0, 1), 100 * np.clip(mean + std, 0, 1),
                      step="post", alpha=0.25, color="C0", label="± 1 std")
    axes.step(grid, 100 * mean, where="post", color="C0", label=f"average of {len(checked)}")
    axes.step(grid, 100 * values[best], where="post", color="C1", linestyle="--", label="best")
    axes.legend(loc="lower right")
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    return path
