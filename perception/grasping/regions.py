"""Expert labelling of good finger-tip regions per object class and task (thesis 4.6.3).

The rules live in ``tasks.yaml`` beside this module (its header explains the format):
a region is a union of rules, each a mesh part optionally narrowed by the position along
a skeleton link, the height within the part and a clearance from another part. The same
rules label the exemplar's surface for learning a task model and judge, on the true mesh
of any instance, whether executed finger tips sit where the task wants them.

The file is read with ``joinery.settings``: every problem of it (an unknown key, a wrong
type, ``from``/``to`` without a ``link``) is reported at once in one ``ConfigError`` naming
the file and the key.

Public surface: :data:`TASKS`, :data:`RULES`, :data:`TRANSFER`, :class:`Rule`,
:func:`load_rules`, :func:`rules_for` and :func:`region_mask`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import numpy as np
import pydantic

from joinery.errors import PerceptionError
from joinery.settings import parse, read_yaml

from ..evaluation import surface_distance
from ..mesh import Mesh, points_tensor
from ..objects import ObjectInstance

RULES_PATH = Path(__file__).resolve().parent / "tasks.yaml"


@dataclass(frozen=True)
class Rule:
    """Points on ``part`` whose projection onto ``link`` (keypoint names a -> b) falls at a
    fraction in [``start``, ``stop``] of the segment, at or above ``z_above`` of the part's
    height (0 = its lowest vertex, 1 = its highest; object frame) and more than
    ``clearance`` metres from part ``clear_of``. Unset narrowings are ignored."""

    part: str
    link: tuple[str, str] | None = None
    start: float = -math.inf
    stop: float = math.inf
    z_above: float | None = None
    clear_of: str | None = None
    clearance: float = 0.02


@dataclass(frozen=True)
class _RuleFile:
    """A rule as written (``from`` is a Python keyword: the field ``from_`` reads it)."""

    part: str
    link: tuple[str, str] | None = None
    from_: Annotated[float, pydantic.Field(alias="from")] = -math.inf
    to: float = math.inf
    z_above: float | None = None
    clear_of: str | None = None
    clearance: float = 0.02

    def __post_init__(self) -> None:
        if self.link is None and (self.from_ != -math.inf or self.to != math.inf):
            raise ValueError("'from'/'to' need a 'link'")

    def rule(self) -> Rule:
        return Rule(self.part, self.link, self.from_, self.to, self.z_above, self.clear_of, self.clearance)


@dataclass(frozen=True)
class _TasksFile:
    """``tasks.yaml`` as written: class -> task -> rules, and target -> source -> keypoint map."""

    classes: dict[str, dict[str, tuple[_RuleFile, ...]]] = field(default_factory=dict)
    transfer: dict[str, dict[str, dict[str, str]]] = field(default_factory=dict)


def load_rules(path: Path = RULES_PATH) -> tuple[dict[str, dict[str, tuple[Rule, ...]]],
                                                 dict[str, dict[str, dict[str, str]]]]:
    """The rules (class -> task -> rules) and transfer maps (target -> source ->
    {target keypoint: source keypoint}) of a tasks file; ``ConfigError`` listing every
    problem of a bad one with its key."""
    data = parse(_TasksFile, read_yaml(Path(path)), str(path))
    rules = {cls: {task: tuple(r.rule() for r in task_rules) for task, task_rules in tasks.items()}
             for cls, tasks in data.classes.items()}
    return rules, data.transfer


RULES, TRANSFER = load_rules()
TASKS: dict[str, tuple[str, ...]] = {cls: tuple(tasks) for cls, tasks in RULES.items()}
"""The task names of every class, in file order."""


def rules_for(object_class: str, task: str) -> tuple[Rule, ...]:
    """The rules of ``task`` for ``object_class``."""
    if object_class not in RULES:
        raise PerceptionError(f"no task regions for object class {object_class!r}; known: {', '.join(RULES)}")
    if task not in RULES[object_class]:
        raise PerceptionError(f"{object_class} has no task {task!r}; known: {', '.join(RULES[object_class])}")
    return RULES[object_class][task]


def nearest_parts(mesh: Mesh, points: np.ndarray) -> np.ndarray:
    """The part index (into ``mesh.part_names``) of the triangle nearest each point (N, 3)."""
    found = mesh.raycasting_scene().compute_closest_points(points_tensor(points))
    return mesh.parts[found["primitive_ids"].numpy().astype(np.int64)]


def _part_index(instance: ObjectInstance, part: str, rule: Rule) -> int:
    if part not in instance.mesh.part_names:
        raise PerceptionError(f"{rule}: {instance.object_class} has no part {part!r}; "
                              f"known: {', '.join(instance.mesh.part_names)}")
    return instance.mesh.part_names.index(part)


def _rule_mask(instance: ObjectInstance, rule: Rule, points: np.ndarray, parts: np.ndarray) -> np.ndarray:
    mesh = instance.mesh
    index = _part_index(instance, rule.part, rule)
    mask = parts == index
    if rule.link is not None:
        a, b = (instance.keypoint(name) for name in rule.link)
        fraction = (points - a) @ (b - a) / float((b - a) @ (b - a))
        mask &= (fraction >= rule.start) & (fraction <= rule.stop)
    if rule.z_above is not None:
        z = mesh.vertices[mesh.triangles[mesh.parts == index].ravel(), 2]
        mask &= points[:, 2] >= z.min() + rule.z_above * (z.max() - z.min())
    if rule.clear_of is not None and mask.any():
        other = _part_index(instance, rule.clear_of, rule)
        distance = surface_distance(points[mask], Mesh.solid(mesh.vertices, mesh.triangles[mesh.parts == other]))
        mask[np.flatnonzero(mask)[distance <= rule.clearance]] = False
    return mask


def region_mask(instance: ObjectInstance, task: str, points: np.ndarray,
                triangle_parts: np.ndarray | None = None, *, rules: Sequence[Rule] | None = None) -> np.ndarray:
    """Which points (N, 3), in the instance's object frame (metres), lie in the good region
    of ``task`` for the instance's class: a boolean (N,).

    ``triangle_parts`` gives each point's part index (into ``instance.mesh.part_names``),
    as for surface samples of known triangles; without it the part of the nearest triangle
    of the true mesh is taken, so points near but off the surface (executed finger tips)
    can be judged. ``rules`` replaces the class's rules from ``tasks.yaml``.
    """
    if rules is None:
        rules = rules_for(instance.object_class, task)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(points) == 0:
        return np.zeros(0, dtype=bool)
    parts = nearest_parts(instance.mesh, points) if triangle_parts is None else np.asarray(triangle_parts)
    if parts.shape != (len(points),):
        raise PerceptionError(f"triangle_parts has shape {parts.shape}, expected ({len(points)},)")
    mask = np.zeros(len(points), dtype=bool)
    for rule in rules:
        mask |= _rule_mask(instance, rule, points, parts)
    return mask
