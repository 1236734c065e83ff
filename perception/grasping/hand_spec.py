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

A hand file is read with ``joinery.settings``: every problem of it (an unknown key, a
wrong type, a vector without one value per joint, a missing URDF) is reported at once in
one ``ConfigError`` naming the file and the key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
from annotated_types import Gt, MinLen

from joinery.errors import ConfigError, PerceptionError
from joinery.settings import parse, read_yaml

HANDS = Path(__file__).resolve().parent / "hands"
"""Shipped hand files: ``panda.yaml`` (pybullet_data's Franka hand) and ``three_finger.yaml`` (ours)."""

Vector = tuple[float, float, float]
Names = Annotated[tuple[Annotated[str, MinLen(1)], ...], MinLen(1)]


@dataclass(frozen=True)
class _Contact:
    point: Vector
    normal: Vector


@dataclass(frozen=True)
class _HandFile:
    """A hand file as written (the keys, types and ranges a hand file may have)."""

    urdf: Annotated[str, MinLen(1)]
    base_link: Annotated[str, MinLen(1)]
    joints: Names
    touch_links: Names
    primary_link: Annotated[str, MinLen(1)]
    primary_contact: _Contact
    approach: Vector
    open: tuple[float, ...]
    eigengrasps: Annotated[tuple[tuple[float, ...], ...], MinLen(1)]
    name: Annotated[str, MinLen(1)] | None = None
    links: tuple[Annotated[str, MinLen(1)], ...] = ()
    closing_steps: Annotated[int, Gt(0)] = 40
    grip_force: Annotated[float, Gt(0)] = 70.0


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


def load_hand_spec(name_or_path: str | Path) -> HandSpec:
    """A shipped hand by name (``panda``, ``three_finger``) or a hand YAML file.

    Raises PerceptionError for an unknown name and ``ConfigError`` listing every problem
    of a hand file: unreadable, no mapping, an unknown key, a wrong type, a joint vector
    without one value per joint, a primary link that is no touch link, a missing URDF, a
    name that cannot be part of a file name; a path to anything but a ``.yaml``/``.yml``
    file is a ``ConfigError`` too.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        if path.suffix or len(path.parts) != 1:
            raise ConfigError(str(path), [f"expected a hand file (.yaml or .yml), found "
                                          f"{'the suffix ' + repr(path.suffix) if path.suffix else 'no suffix'}"])
        path = HANDS / f"{name_or_path}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in HANDS.glob("*.yaml"))
            raise PerceptionError(f"unknown hand {name_or_path!r}; known: {', '.join(known)}")
    hand = parse(_HandFile, read_yaml(path), str(path))
    urdf = _resolve(hand.urdf, path.parent)
    problems = _problems(hand, urdf)
    if problems:
        raise ConfigError(str(path), problems)
    point, normal = np.asarray(hand.primary_contact.point), np.asarray(hand.primary_contact.normal)
    approach = np.asarray(hand.approach)
    return HandSpec(name=hand.name or path.stem, urdf=urdf, base_link=hand.base_link, links=hand.links,
                    joints=hand.joints, touch_links=hand.touch_links, primary_link=hand.primary_link,
                    primary_point=point, primary_normal=normal / np.linalg.norm(normal),
                    approach=approach / np.linalg.norm(approach), open=np.asarray(hand.open),
                    eigengrasps=tuple(np.asarray(e) for e in hand.eigengrasps), closing_steps=hand.closing_steps,
                    grip_force=hand.grip_force)


def _problems(hand: _HandFile, urdf: Path) -> list[str]:
    """What is wrong with a well-typed hand file as a whole."""
    joints = f"{len(hand.joints)} joint{'s' if len(hand.joints) > 1 else ''} ({', '.join(hand.joints)})"
    problems = []
    if hand.name is not None and not re.fullmatch(r"[A-Za-z0-9_.-]+", hand.name):
        problems.append(f"key name: expected letters, digits, '_', '-' or '.' (it names cache files), "
                        f"found {hand.name!r}")
    if hand.primary_link not in hand.touch_links:
        problems.append(f"key primary_link: {hand.primary_link!r} is not one of the touch links "
                        f"({', '.join(hand.touch_links)})")
    if len(hand.open) != len(hand.joints):
        problems.append(f"key open: expected one value for each of the {joints}, found {list(hand.open)}")
    for index, eigengrasp in enumerate(hand.eigengrasps):
        if len(eigengrasp) != len(hand.joints) or not any(eigengrasp):
            problems.append(f"key eigengrasps[{index}]: expected a non-zero value for each of the {joints}, "
                            f"found {list(eigengrasp)}")
    for key, vector in (("primary_contact.normal", hand.primary_contact.normal), ("approach", hand.approach)):
        if not any(vector):
            problems.append(f"key {key}: expected a non-zero vector, found {list(vector)}")
    if not urdf.is_file():
        problems.append(f"key urdf: {'is not a file' if urdf.exists() else 'file not found'}: {urdf}")
    return problems
