"""One grasp trial as the thesis ran them: perceive, plan for a task, execute the lift test,
judge stability and task suitability.

The grasp is planned on the perception pipeline's output only; the true mesh is used
for the simulation and for judging: a stable grasp suits a task when every finger
that touches the object touches it mostly inside the task's region (``tasks.yaml``)
of the true instance.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from joinery.se3 import Pose

from ..keypoints.model import TrainedModel
from ..objects import ObjectInstance
from ..scan import Scan, scan
from .grasp import Grasp
from .hand import Hand
from .lift import LiftResult, lift_test
from .planner import GraspingConfig, plan_task_grasp
from .regions import TASKS, region_mask
from .synthesis import GraspPlan

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrialResult:
    """The scan, the grasp plan and its task scores, the executed grasp (the plan's best), the
    lift result, and per region task whether the grasp's fingers touched it (judged on the
    true mesh)."""

    scan: Scan
    plan: GraspPlan
    task_scores: np.ndarray | None
    grasp: Grasp
    lift: LiftResult
    suits: dict[str, bool]

    @property
    def stable(self) -> bool:
        return self.lift.stable


def suits(instance: ObjectInstance, task: str, contacts: dict[str, np.ndarray]) -> bool:
    """Whether every touching link's contacts lie mostly in the task's region of the true mesh."""
    touching = [points for points in contacts.values() if len(points)]
    return bool(touching) and all(np.mean(region_mask(instance, task, points)) >= 0.5 for points in touching)


def run_trial(instance: ObjectInstance, task: str, hand: Hand, model: TrainedModel, seed: int = 0,
              config: GraspingConfig | None = None, transfer_from: str | None = None,
              scanned: Scan | None = None) -> TrialResult:
    """Scan the instance (or reuse ``scanned``), plan a grasp for ``task`` and lift it."""
    scanned = scanned or scan(instance, model, seed=seed)
    plan, scores = plan_task_grasp(scanned.perceived, task, hand, config, seed, transfer_from)
    grasp = plan.best
    lifted = lift_test(instance, Pose.from_matrix(scanned.pose), grasp, hand.spec, seed=seed)
    judged = {region_task: lifted.stable and suits(instance, region_task, lifted.contacts)
              for region_task in TASKS[instance.object_class]}
    log.info("%s %d, %s: %s (%s), suits %s, planned in %.2f s", instance.object_class, instance.index, task,
             "stable" if lifted.stable else "not stable", lifted.reason, judged, plan.seconds)
    return TrialResult(scanned, plan, scores, grasp, lifted, judged)
