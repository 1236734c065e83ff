"""Pictures of perception results (matplotlib, headless)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np

from .psdf import SurfaceCloud
from .render import View

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the headless backend)


def uncertainty_figure(clouds: Sequence[SurfaceCloud], path: Path, title: str = "") -> Path:
    """One panel per number of fused views, points coloured by σ (mm) on a shared scale (thesis Fig. 11)."""
    limit = max(float(np.percentile(cloud.sigma, 98)) for cloud in clouds) * 1000
    everything = np.concatenate([cloud.points for cloud in clouds])
    centre, radius = everything.mean(axis=0), np.abs(everything - everything.mean(axis=0)).max()
    figure = plt.figure(figsize=(4 * len(clouds), 4.4))
    for number, cloud in enumerate(clouds, 1):
        axes = figure.add_subplot(1, len(clouds), number, projection="3d")
        shown = cloud.points[:: max(1, len(cloud) // 20000)]
        sigma = cloud.sigma[:: max(1, len(cloud) // 20000)] * 1000
        scatter = axes.scatter(*shown.T, c=sigma, s=0.4, cmap="viridis", vmin=0, vmax=limit)
        axes.set_title(f"{number} view{'s' if number > 1 else ''}: {len(cloud)} points,\n"
                       f"median σ {np.median(sigma):.2f} mm")
        for set_limits, c in zip((axes.set_xlim, axes.set_ylim, axes.set_zlim), centre, strict=True):
            set_limits(c - radius, c + radius)
        axes.set_box_aspect((1, 1, 1))
        axes.view_init(elev=30, azim=-60)
        axes.set_axis_off()
    figure.colorbar(scatter, ax=figure.axes, shrink=0.6, label="σ (mm)")
    if title:
        figure.suptitle(title)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return Path(path)


def keypoint_figure(views: Sequence[View], detected: Sequence[np.ndarray], names: Sequence[str],
                    path: Path, truth: Sequence[np.ndarray] | None = None) -> Path:
    """The views cropped to the object with detected keypoints (dots) and, if given, the truth (crosses)."""
    figure, axes = plt.subplots(1, len(views), figsize=(3.2 * len(views), 3.4), squeeze=False)
    for index, (view, uv) in enumerate(zip(views, detected, strict=True)):
        ax = axes[0, index]
        rows, cols = np.nonzero(view.mask)
        pad = 20
        top, left = max(rows.min() - pad, 0), max(cols.min() - pad, 0)
        ax.imshow(view.rgb[top:rows.max() + pad, left:cols.max() + pad])
        colours = plt.cm.tab10(np.arange(len(names)) % 10)
        ax.scatter(uv[:, 0] - left, uv[:, 1] - top, s=22, c=colours, edgecolors="white", linewidths=0.6)
        if truth is not None:
            ax.scatter(truth[index][:, 0] - left, truth[index][:, 1] - top, s=40, c=colours, marker="x")
        ax.set_title(f"view {index + 1}")
        ax.set_axis_off()
    figure.legend(handles=[plt.Line2D([], [], marker="o", ls="", color=plt.cm.tab10(i % 10), label=name)
                           for i, name in enumerate(names)], loc="lower center", ncol=len(names), fontsize=8)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return Path(path)
