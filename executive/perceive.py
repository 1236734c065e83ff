"""Perception on the command line: finding the keypoint model, reporting scans and grasps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from joinery.perception.grasping.records import grasp_record, write_grasp
from joinery.perception.grasping.trial import TrialResult
from joinery.perception.keypoints.model import TrainedModel
from joinery.perception.keypoints.training import load_or_train
from joinery.perception.objects import ObjectInstance
from joinery.perception.records import keypoint_record, write_scan
from joinery.perception.scan import Scan


def keypoint_model(object_class: str, path: str | None) -> TrainedModel:
    """The model file at ``path``, or the default model of the class (trained when missing)."""
    if path:
        return TrainedModel.load(Path(path))
    print(f"loading the {object_class} keypoint model (training it first takes a few minutes)", flush=True)
    return load_or_train(object_class)


def report_scan(scan: Scan, instance: ObjectInstance, out: Path) -> str:
    """Write the scan's files and describe them."""
    paths = write_scan(scan, instance, out)
    record = keypoint_record(scan, instance)
    lines = [f"{instance.object_class} {instance.index}: {len(scan.views)} views, "
             f"{record['surface']['points']} surface points, median σ {record['surface']['median_sigma_mm']:.2f} mm, "
             f"{scan.seconds:.1f} s"]
    for name, entry in record["keypoints"].items():
        lines.append(f"  {name:<14} {np.round(entry['position'], 4).tolist()}  error {entry['error_mm']:.1f} mm  "
                     f"views {entry['views']}")
    lines += [f"wrote {path}" for path in paths.values()]
    return "\n".join(lines)


def report_grasp(result: TrialResult, task: str, out: Path) -> str:
    """Write the grasp trial's files and describe them."""
    paths = write_grasp(result, task, out)
    record = grasp_record(result, task)
    grasp, lift = record["grasp"], record["lift"]
    lines = [f"{record['class']} for {task}: {grasp['candidates']} candidates in {grasp['planning_seconds']:.2f} s, "
             f"best score {grasp['score']:.3f} (P1 {grasp['P1']:.2f}, P2 {grasp['P2']:.2f}, P3 {grasp['P3']:.2f})",
             f"lift test: {'stable' if lift['stable'] else 'not stable'} ({lift['reason']}), "
             f"rose {lift['lifted']:.3f} m",
             "suits: " + ", ".join(f"{name} {'yes' if ok else 'no'}" for name, ok in record["suits"].items())]
    lines += [f"wrote {path}" for path in paths.values()]
    return "\n".join(lines)
