"""Files of a scan: the surface cloud as PLY with σ, keypoints as JSON, pictures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import open3d as o3d

from ._open3d import tensor
from .figures import keypoint_figure, uncertainty_figure
from .objects import ObjectInstance
from .psdf import SurfaceCloud
from .scan import Scan


def write_cloud(cloud: SurfaceCloud, path: Path) -> Path:
    """Binary PLY with x, y, z, nx, ny, nz and the per-point ``sigma`` (m)."""
    points = o3d.t.geometry.PointCloud(tensor(cloud.points.astype(np.float32)))
    points.point.normals = tensor(cloud.normals.astype(np.float32))
    points.point.sigma = tensor(cloud.sigma.astype(np.float32)[:, None])
    o3d.t.io.write_point_cloud(Path(path), points)
    return Path(path)


def keypoint_record(scan: Scan, instance: ObjectInstance) -> dict:
    """The keypoints, skeleton and frames in world metres, with the error against the instance's truth."""
    perceived = scan.perceived
    truth = instance.keypoints @ scan.pose[:3, :3].T + scan.pose[:3, 3]
    errors = np.linalg.norm(perceived.keypoints - truth, axis=1) * 1000
    return {
        "class": perceived.object_class,
        "instance": instance.index,
        "keypoints": {name: {"position": point.round(6).tolist(), "views": list(views),
                             "error_mm": round(float(err), 3)}
                      for name, point, views, err in zip(perceived.keypoint_names, perceived.keypoints,
                                                         perceived.views_used, errors, strict=True)},
        "links": [{"from": perceived.keypoint_names[a], "to": perceived.keypoint_names[b], "part": part}
                  for (a, b), part in zip(perceived.links, perceived.link_parts, strict=True)],
        "frames": [{"keypoint": perceived.keypoint_names[f.keypoint], "link": f.link, "length": round(f.length, 6),
                    "pose": f.pose.round(6).tolist()} for f in perceived.frames],
        "surface": {"points": len(perceived.cloud),
                    "median_sigma_mm": round(float(np.median(perceived.cloud.sigma)) * 1000, 4)},
        "seconds": round(scan.seconds, 3),
    }


def write_scan(scan: Scan, instance: ObjectInstance, directory: Path) -> dict[str, Path]:
    """Write cloud.ply, keypoints.json, uncertainty.png and keypoints.png into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    perceived = scan.perceived
    truth = instance.keypoints @ scan.pose[:3, :3].T + scan.pose[:3, 3]
    projected = [view.camera.project(truth)[0] for view in scan.views]
    label = f"{instance.object_class} {instance.index}"
    paths = {
        "cloud": write_cloud(perceived.cloud, directory / "cloud.ply"),
        "uncertainty": uncertainty_figure(scan.clouds, directory / "uncertainty.png", f"pSDF of {label}"),
        "keypoint_views": keypoint_figure(scan.views, perceived.detections, perceived.keypoint_names,
                                          directory / "keypoints.png", projected),
    }
    keypoints = directory / "keypoints.json"
    keypoints.write_text(json.dumps(keypoint_record(scan, instance), indent=2) + "\n")
    paths["keypoints"] = keypoints
    return paths
