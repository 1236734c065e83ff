"""What a hand is for grasp synthesis, read from a YAML file beside its URDF.

A hand file names the URDF (a path relative to the YAML file, or ``pybullet_data:``
followed by a path inside pybullet_data), the base link whose frame is the hand's
pose, the actuated joints, the touch links (links that may contact the object), the
primary link placed on a sampled surface point with its contact point and outward
pad normal (in the primary link's frame), the approach axis (base frame; the hand
moves along it towards the object), the open joint positions and the eigengrasps: a
joint position q(a) = open + a · e for amplitude a in [0, 1] (clipped to the joint
limits), closing over ``closing_steps`` steps. ``links`` optionally keeps only some
URDF links (the Panda hand out of the whole arm). Lengths in metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from joinery.errors import PerceptionError

HANDS = Path(__file__).resolve().parent / "hands"
"""Shipped hand files: ``panda.yaml`` (pybullet_data's Franka hand) and ``three_finger.yaml`` (ours)."""


@dataclass(frozen=True)
class HandSpec:
    name: str
    urdf: Path
    base_link: str
    links: tuple[str, ...]
    joints: tuple[str, ...]
    touch_links: tuple[str, ...]
    primary_link: str
    primary_point: np.ndarray
    primary_normal: np.ndarray
    approach: np.ndarray
    open: np.ndarray
    eigengrasps: tuple[np.ndarray, ...]
    closing_steps: int
    grip_force: float

    def joint_positions(self, eigengrasp: int, amplitude: float | np.ndarray) -> np.ndarray:
        """Joint positions (..., J) at ``amplitude`` along eigengrasp ``eigengrasp`` (before limits)."""
        amplitude = np.asarray(amplitude, dtype=float)
        return self.open + amplitude[..., None] * self.eigengrasps[eigengrasp]


def _resolve(path: str, beside: Path) -> Path:
    if path.startswith("pybullet_data:"):
        import pybullet_data

        return Path(pybullet_data.getDataPath()) / path.removeprefix("pybullet_data:")
    return (beside / path).resolve()


def _vector(data: dict, key: str, size: int, path: Path) -> np.ndarray:
    value = np.asarray(data.get(key, []), dtype=float)
    if value.shape != (size,):
        raise PerceptionError(f"{path}: {key} must be a list of {size} numbers, got {data.get(key)!r}")
    return value


def load_hand_spec(name_or_path: str | Path) -> HandSpec:
    """A shipped hand by name (``panda``, ``three_finger``) or a hand YAML file."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = HANDS / f"{name_or_path}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in HANDS.glob("*.yaml"))
            raise PerceptionError(f"unknown hand {name_or_path!r}; known: {', '.join(known)}")
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise PerceptionError(f"{path}: cannot read the hand file ({error})") from error
    problems = [f"missing key {key}" for key in ("urdf", "base_link", "joints", "touch_links", "primary_link",
                                                    "eigengrasps", "open") if not data.get(key)]
    if problems:
        raise PerceptionError(f"{path}: {'; '.join(problems)} (a hand needs touch links and eigengrasps)")
    joints = tuple(data["joints"])
    touch = tuple(data["touch_links"])
    if data["primary_link"] not in touch:
        raise PerceptionError(f"{path}: primary_link {data['primary_link']!r} is not one of the touch links {touch}")
    primary = data.get("primary_contact", {})
    eigengrasps = tuple(np.asarray(e, dtype=float) for e in data["eigengrasps"])
    for index, eigengrasp in enumerate(eigengrasps):
        if eigengrasp.shape != (len(joints),) or not np.any(eigengrasp):
            raise PerceptionError(f"{path}: eigengrasp {index} must give a non-zero value for each of the "
                                  f"{len(joints)} joints {joints}")
    urdf = _resolve(str(data["urdf"]), path.parent)
    if not urdf.is_file():
        raise PerceptionError(f"{path}: URDF {urdf} does not exist")
    normal = _vector(primary, "normal", 3, path)
    approach = _vector(data, "approach", 3, path)
    return HandSpec(name=str(data.get("name", path.stem)), urdf=urdf, base_link=str(data["base_link"]),
                    links=tuple(data.get("links", ())), joints=joints, touch_links=touch,
                    primary_link=str(data["primary_link"]), primary_point=_vector(primary, "point", 3, path),
                    primary_normal=normal / np.linalg.norm(normal), approach=approach / np.linalg.norm(approach),
                    open=_vector(data, "open", len(joints), path), eigengrasps=eigengrasps,
                    closing_steps=int(data.get("closing_steps", 40)), grip_force=float(data.get("grip_force", 70.0)))
