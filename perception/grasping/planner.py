"""Grasp planning for a task on a perceived object: task functions → scores → Algorithm 1.

A task is ``baseline`` (P1 and P2 only), ``stability`` (P3 = the centre preference)
or one of the class's task models (``handover``, ``tool_use``; ``tasks.yaml``),
optionally borrowed from another class (``transfer_from``, thesis H2). Settings come
from ``grasping.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np

from joinery.errors import ConfigError, PerceptionError
from joinery.settings import parse, read_yaml

from ..scan import PerceivedObject
from .hand import Hand
from .regions import TASKS
from .scores import ScoreWeights, centre_preference
from .synthesis import GraspPlan, SynthesisSettings, plan_grasp
from .task_model import TaskModel, fit_task_model, score, transferred

CONFIG = Path(__file__).resolve().parent / "grasping.yaml"
BASELINE = "baseline"


@dataclass(frozen=True)
class GraspingConfig:
    """Eq. 4 weights with and without the task term, the task functions of each task and
    the synthesis settings."""

    weights: ScoreWeights
    baseline: ScoreWeights
    functions: dict[str, tuple[str, ...]]
    synthesis: SynthesisSettings

    @staticmethod
    def load(path: Path = CONFIG) -> GraspingConfig:
        """Read a grasping settings file; raise ``ConfigError`` listing every problem with its key."""
        data = parse(_GraspingFile, read_yaml(Path(path)), str(path))
        problems = []
        for key, weights in (("weights", data.weights), ("baseline", data.baseline)):
            values = [weights.contact, weights.recovery, weights.task]
            if min(values) < 0 or sum(values) <= 0:
                problems.append(f"key {key}: expected weights of at least 0 with a positive sum, found {values}")
        if data.synthesis.sampling not in ("uniform", "task"):
            problems.append(f"key synthesis.sampling: expected 'uniform' or 'task', found {data.synthesis.sampling!r}")
        if problems:
            raise ConfigError(str(path), problems)
        functions: dict[str, tuple[str, ...]] = {task: tuple(names) for task, names in data.functions.items()}
        return GraspingConfig(data.weights, data.baseline, functions, data.synthesis)


@dataclass(frozen=True)
class _GraspingFile:
    """``grasping.yaml`` as written: per task, the task functions whose product is P3."""

    weights: ScoreWeights
    baseline: ScoreWeights
    functions: dict[str, tuple[Literal["model", "centre"], ...]]
    synthesis: SynthesisSettings = SynthesisSettings()


@lru_cache(maxsize=1)
def default_config() -> GraspingConfig:
    """``grasping.yaml`` beside this module, read once."""
    return GraspingConfig.load()


def tasks_of(object_class: str) -> tuple[str, ...]:
    """Every task a grasp of the class can be planned for."""
    if object_class not in TASKS:
        raise PerceptionError(f"unknown class {object_class!r}; known: {', '.join(TASKS)}")
    return (BASELINE, "stability") + TASKS[object_class]


def check_task(object_class: str, task: str) -> None:
    """A :class:`PerceptionError` unless a grasp of the class can be planned for ``task``."""
    if task not in tasks_of(object_class):
        raise PerceptionError(f"unknown task {task!r} for a {object_class}; known: {', '.join(tasks_of(object_class))}")


@lru_cache(maxsize=64)
def task_model(object_class: str, task: str, transfer_from: str | None = None) -> TaskModel:
    """The fitted task model (cached), the source class's relabelled one when transferring."""
    if transfer_from is None:
        return fit_task_model(object_class, task)
    return transferred(task_model(transfer_from, task), object_class)


def task_scores(perceived: PerceivedObject, task: str, config: GraspingConfig,
                transfer_from: str | None = None) -> np.ndarray | None:
    """The task functions' scores (j, N) on the perceived cloud; None for the baseline."""
    check_task(perceived.object_class, task)
    if task == BASELINE:
        return None
    points = perceived.cloud.points
    rows = []
    for function in config.functions[task]:
        if function == "centre":
            centre = points.mean(axis=0)
            rows.append(centre_preference(points, centre, float(np.max(np.linalg.norm(points - centre, axis=1)))))
        else:
            model = task_model(perceived.object_class, task, transfer_from)
            rows.append(score(model, perceived.keypoints, perceived.links, points))
    return np.array(rows)


def plan_task_grasp(perceived: PerceivedObject, task: str, hand: Hand, config: GraspingConfig | None = None,
                    seed: int = 0, transfer_from: str | None = None) -> tuple[GraspPlan, np.ndarray | None]:
    """The best grasp of ``hand`` on the perceived object for ``task``, and the task scores used."""
    config = config or default_config()
    scores = task_scores(perceived, task, config, transfer_from)
    weights = config.baseline if task == BASELINE else config.weights
    return plan_grasp(hand, perceived.cloud, scores, weights, config.synthesis, seed), scores
