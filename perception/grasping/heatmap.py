"""Heat maps of task suitability (thesis Fig. 17 and 20): 3D scatters coloured by T.

By convention the first panel is the exemplar with its labelled good points (T = 1) and
the rest are new instances' clouds scored by a task model. Matplotlib runs headless (Agg).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from joinery.errors import PerceptionError


def heatmap_figure(points_list: Sequence[np.ndarray], scores_list: Sequence[np.ndarray],
                   titles: Sequence[str], path: str | Path, point_size: float = 2.0) -> Path:
    """Write one 3D scatter panel per cloud (N, 3) coloured by its scores (N,) in [0, 1]
    (viridis, shared colour bar) to ``path`` (PNG; folders made) and return the path."""
    if not len(points_list) == len(scores_list) == len(titles) or not points_list:
        raise PerceptionError(f"heat map needs as many clouds, score arrays and titles (at least one), got "
                              f"{len(points_list)}, {len(scores_list)} and {len(titles)}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    count = len(points_list)
    figure = plt.figure(figsize=(3.4 * count + 0.9, 3.6))
    figure.subplots_adjust(left=0.0, right=1 - 0.9 / (3.4 * count + 0.9), bottom=0.0, top=0.93, wspace=0.0)
    scatter = None
    for panel, (points, scores, title) in enumerate(zip(points_list, scores_list, titles, strict=True), 1):
        points, scores = np.asarray(points, dtype=float).reshape(-1, 3), np.asarray(scores, dtype=float)
        if scores.shape != (len(points),):
            raise PerceptionError(f"panel {title!r}: {len(points)} points but scores of shape {scores.shape}")
        axes = figure.add_subplot(1, count, panel, projection="3d")
        order = np.argsort(scores)                    # high scores drawn last, on top
        scatter = axes.scatter(*points[order].T, c=scores[order], cmap="viridis", vmin=0.0, vmax=1.0,
                               s=point_size, depthshade=False)
        low, high = points.min(axis=0), points.max(axis=0)
        centre, half = (low + high) / 2, max(float((high - low).max()) / 2, 1e-6)
        axes.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half),
                 zlim=(centre[2] - half, centre[2] + half))
        axes.set_box_aspect((1, 1, 1), zoom=1.25)
        axes.set_title(title, fontsize=9)
        axes.set_xticklabels([]), axes.set_yticklabels([]), axes.set_zticklabels([])
    bar = figure.add_axes((1 - 0.75 / (3.4 * count + 0.9), 0.15, 0.12 / (3.4 * count + 0.9), 0.7))
    assert scatter is not None   # there is at least one panel
    figure.colorbar(scatter, cax=bar, label="task suitability T")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
