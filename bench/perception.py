"""Perception benchmark: pSDF reconstruction of cups against ground truth and open3d's own
integration, and keypoints on held-out instances of every class.

    .venv/bin/python bench/perception.py [--runs N] [--instances M] [--classes C ...] [--json]

Reconstruction: a held-out cup (instances 1000.., one per run) from 4 noisy D415
views at 2 mm voxels; chamfer distance, F-score at 2 mm, the share of points within
two predicted σ of the true surface, and the time per view of our pSDF update and of
open3d's ``integrate`` measured alternately on the same views (medians over runs).
Keypoints: M held-out instances per class (never trained on) scanned from 4 views;
PCK at 0.1 of the object's 2D bounding-box diagonal and the median error of the
triangulated 3D keypoints. Missing keypoint models are trained first (minutes).
Targets: fscore_2mm >= 0.90 and >= open3d's; sigma_within_2 in 0.85..0.99;
integrate_ms <= 3x open3d_integrate_ms; pck_01 >= 0.90; keypoint_3d_median_mm <= 5.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np

from joinery.perception.evaluation import exposed_samples, score_reconstruction, seen_by, surface_distance
from joinery.perception.keypoints.cropping import mask_bounds
from joinery.perception.keypoints.data import held_out_indices
from joinery.perception.keypoints.training import load_or_train
from joinery.perception.measurement import measure
from joinery.perception.objects import OBJECT_CLASSES, make_instance
from joinery.perception.psdf import PsdfVolume
from joinery.perception.render import Scene
from joinery.perception.scan import ScanSettings, capture, place, scan, scan_cameras
from joinery.perception.tsdf_baseline import Open3dTsdf

TIMING_REPEATS = 5
OPEN3D_THRESHOLDS = (1.0, 2.0, 3.0)


def _timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def reconstruction_run(seed: int, settings: ScanSettings) -> dict:
    """One cup: our pSDF and open3d's TSDF on the same noisy views."""
    instance = make_instance("cup", held_out_indices(seed + 1)[-1])
    rng = np.random.default_rng(seed)
    scene = Scene(instance.mesh, place(instance, rng), instance.colours)
    low, high = scene.mesh.bounds()
    cameras = scan_cameras((low + high) / 2, settings, rng)
    views = capture(scene, cameras, rng)
    start = time.perf_counter()
    measurements = [measure(view, settings.measurement) for view in views]
    measure_ms = 1000 * (time.perf_counter() - start) / len(views)
    segmented = [np.where(view.mask, view.depth, 0.0) for view in views]
    ours_ms, theirs_ms = [], []
    for _ in range(TIMING_REPEATS):
        volume, baseline = PsdfVolume(settings.fusion), Open3dTsdf(settings.fusion)
        ours_ms.append(1000 * _timed(lambda volume=volume: [volume.integrate(m.depth, m.sigma, m.camera)
                                                            for m in measurements]))
        theirs_ms.append(1000 * _timed(lambda baseline=baseline: [baseline.integrate(d, v.camera)
                                                                  for d, v in zip(segmented, views, strict=True)]))
    cloud = volume.extract()
    points, normals = exposed_samples(scene.mesh, 200_000, rng)
    truth = points[seen_by(points, normals, scene, cameras)]
    ours = score_reconstruction(cloud.points, scene.mesh, truth)
    distance = surface_distance(cloud.points, scene.mesh)
    theirs = max((score_reconstruction(baseline.extract(t), scene.mesh, truth) for t in OPEN3D_THRESHOLDS),
                 key=lambda s: s.fscore)
    return {"instance": instance.index, "points": len(cloud), "chamfer_mm": ours.chamfer_mm, "fscore_2mm": ours.fscore,
            "precision": ours.precision, "recall": ours.recall,
            "sigma_within_2": float(np.mean(distance <= 2 * cloud.sigma)),
            "median_sigma_mm": 1000 * float(np.median(cloud.sigma)),
            "integrate_ms": statistics.median(ours_ms) / len(views),
            "open3d_integrate_ms": statistics.median(theirs_ms) / len(views), "measure_ms": measure_ms,
            "open3d_fscore_2mm": theirs.fscore, "open3d_chamfer_mm": theirs.chamfer_mm}


def keypoint_runs(object_class: str, count: int, settings: ScanSettings) -> dict:
    """Scan ``count`` held-out instances of the class; 2D PCK@0.1 and 3D errors."""
    model = load_or_train(object_class)
    correct, total, errors_3d, errors_2d, seconds = 0, 0, [], [], []
    for seed, index in enumerate(held_out_indices(count)):
        instance = make_instance(object_class, index)
        result = scan(instance, model, settings, seed=seed)
        truth = instance.keypoints @ result.pose[:3, :3].T + result.pose[:3, 3]
        for view, uv in zip(result.views, result.perceived.detections, strict=True):
            error = np.linalg.norm(uv - view.camera.project(truth)[0], axis=1)
            low, high = mask_bounds(view.mask)
            correct += int(np.sum(error <= 0.1 * np.linalg.norm(high - low)))
            total += len(error)
            errors_2d.extend(error)
        errors_3d.extend(1000 * np.linalg.norm(result.perceived.keypoints - truth, axis=1))
        seconds.append(result.seconds)
    return {"class": object_class, "instances": count, "keypoints": total, "pck_01": correct / total,
            "median_px": float(np.median(errors_2d)), "errors_3d_mm": errors_3d,
            "keypoint_3d_median_mm": float(np.median(errors_3d)), "scan_s": statistics.median(seconds),
            "train_s": model.seconds}


def _table(title: str, rows: list[dict], columns: list[tuple[str, str, str]]) -> str:
    cells = [[h for h, _, _ in columns]] + [[format(row[k], f) if f else str(row[k]) for _, k, f in columns]
                                            for row in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(columns))]
    return "\n".join([title] + ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in cells])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="cups reconstructed (default 5)")
    parser.add_argument("--instances", type=int, default=5, help="held-out instances per class (default 5)")
    parser.add_argument("--classes", nargs="*", default=list(OBJECT_CLASSES), choices=OBJECT_CLASSES,
                        help="classes for the keypoint figures (none: reconstruction only)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the headline figures")
    args = parser.parse_args(argv)
    settings = ScanSettings()
    cups = [reconstruction_run(seed, settings) for seed in range(args.runs)]
    classes = [keypoint_runs(c, args.instances, settings) for c in args.classes]
    headline = {key: statistics.median(run[key] for run in cups) for key in
                ("chamfer_mm", "fscore_2mm", "sigma_within_2", "integrate_ms", "open3d_integrate_ms",
                 "open3d_fscore_2mm")}
    if classes:
        headline["pck_01"] = sum(c["pck_01"] * c["keypoints"] for c in classes) / sum(c["keypoints"] for c in classes)
        headline["keypoint_3d_median_mm"] = float(np.median(np.concatenate([c["errors_3d_mm"] for c in classes])))
    if args.json:
        print(json.dumps(headline))
        return 0
    print(_table(f"Reconstruction: held-out cups, {settings.views} views, {settings.fusion.voxel_size * 1000:g} mm "
                 "voxels (per-view times are medians of 5 alternating repeats)", cups,
                 [("cup", "instance", ""), ("points", "points", ""), ("chamfer mm", "chamfer_mm", ".3f"),
                  ("F@2mm", "fscore_2mm", ".3f"), ("precision", "precision", ".3f"), ("recall", "recall", ".3f"),
                  ("within 2σ", "sigma_within_2", ".3f"), ("median σ mm", "median_sigma_mm", ".3f"),
                  ("pSDF ms", "integrate_ms", ".2f"), ("open3d ms", "open3d_integrate_ms", ".2f"),
                  ("σ model ms", "measure_ms", ".1f"), ("open3d F@2mm", "open3d_fscore_2mm", ".3f"),
                  ("open3d chamfer", "open3d_chamfer_mm", ".3f")]))
    print(f"pSDF / open3d integrate time: {headline['integrate_ms'] / headline['open3d_integrate_ms']:.2f}\n")
    if classes:
        print(_table(f"Keypoints: held-out instances, {settings.views} views each", classes,
                     [("class", "class", ""), ("instances", "instances", ""), ("keypoints", "keypoints", ""),
                      ("PCK@0.1", "pck_01", ".3f"), ("median px", "median_px", ".2f"),
                      ("3D median mm", "keypoint_3d_median_mm", ".2f"), ("scan s", "scan_s", ".2f"),
                      ("train s", "train_s", ".0f")]))
    print("\n" + json.dumps(headline))
    return 0


if __name__ == "__main__":
    sys.exit(main())
