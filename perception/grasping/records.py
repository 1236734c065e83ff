"""Files of a grasp trial: the heat map, the chosen grasp and the lift result."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .heatmap import heatmap_figure
from .regions import TASKS
from .task_model import exemplar_labels
from .trial import TrialResult


def grasp_record(result: TrialResult, task: str) -> dict:
    """The chosen grasp (world frame, metres) with its criteria and the lift test's outcome."""
    best, lift = result.plan.best, result.lift
    return {
        "class": result.scan.perceived.object_class,
        "task": task,
        "grasp": {**best.as_dict(), "candidates": len(result.plan.candidates),
                  "planning_seconds": round(result.plan.seconds, 3)},
        "lift": {"stable": lift.stable, "reason": lift.reason, "lifted": round(lift.lifted, 4),
                 "contacts": {link: points.round(5).tolist() for link, points in lift.contacts.items()},
                 "sim_seconds": round(lift.sim_seconds, 3), "wall_seconds": round(lift.wall_seconds, 3)},
        "suits": result.suits,
    }


def write_grasp(result: TrialResult, task: str, directory: Path) -> dict[str, Path]:
    """Write grasp.json and, for a task with task functions, heatmap.png into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    perceived = result.scan.perceived
    paths = {}
    if result.task_scores is not None:
        scores = np.prod(result.task_scores, axis=0)
        panels, values, titles = [perceived.cloud.points], [scores], [f"{perceived.object_class}: {task} score T"]
        if task in TASKS[perceived.object_class]:
            points, good = exemplar_labels(perceived.object_class, task)
            panels.insert(0, points)
            values.insert(0, good.astype(float))
            titles.insert(0, "exemplar: labelled good region")
        paths["heatmap"] = heatmap_figure(panels, values, titles, directory / "heatmap.png")
    grasp = directory / "grasp.json"
    grasp.write_text(json.dumps(grasp_record(result, task), indent=2) + "\n")
    paths["grasp"] = grasp
    return paths
