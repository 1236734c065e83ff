"""Expert labelling of good finger-tip regions per object class and task (thesis 4.6.3).

The rules live in ``tasks.yaml`` beside this module (its header explains the format):
a region is a union of rules, each a mesh part optionally narrowed by the position along
a skeleton link, the height within the part and a clearance from another part. The same
rules label the exemplar's surface for learning a task model and judge, on the true mesh
of any instance, whether executed finger tips sit where the task wants them.

Public surface: :data:`TASKS`, :data:`RULES`, :data:`TRANSFER`, :class:`Rule`,
:func:`load_rules`, :func:`rules_for` and :func:`region_mask`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from joinery.errors import PerceptionError

from ..evaluation import surface_distance
from ..mesh import Mesh, points_tensor
from ..objects import ObjectInstance

RULES_PATH = Path(__file__).resolve().parent / "tasks.yaml"

_KEYS = {"part", "link", "from", "to", "z_above", "clear_of", "clearance"}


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

    @staticmethod
    def parse(data: Mapping, where: str = "rule") -> Rule:
        """A rule from its YAML mapping (keys ``part``, ``link``, ``from``, ``to``, ``z_above``,
        ``clear_of``, ``clearance``)."""
        if not isinstance(data, Mapping) or "part" not in data:
            raise PerceptionError(f"{where}: a rule is a mapping with at least 'part', got {data!r}")
        unknown = set(data) - _KEYS
        if unknown:
            raise PerceptionError(f"{where}: unknown rule keys {sorted(unknown)}; known: {sorted(_KEYS)}")
        link = data.get("link")
        if link is not None and (len(link) != 2 or not all(isinstance(n, str) for n in link)):
            raise PerceptionError(f"{where}: 'link' must be two keypoint names, got {link!r}")
        if ("from" in data or "to" in data) and link is None:
            raise PerceptionError(f"{where}: 'from'/'to' need a 'link'")
        return Rule(str(data["part"]), tuple(link) if link else None,
                    float(data.get("from", -math.inf)), float(data.get("to", math.inf)),
                    None if data.get("z_above") is None else float(data["z_above"]),
                    data.get("clear_of"), float(data.get("clearance", 0.02)))


def load_rules(path: Path = RULES_PATH) -> tuple[dict[str, dict[str, tuple[Rule, ...]]],
                                                 dict[str, dict[str, dict[str, str]]]]:
    """The rules (class -> task -> rules) and transfer maps (target -> source ->
    {target keypoint: source keypoint}) of a tasks file."""
    data = yaml.safe_load(Path(path).read_text())
    rules = {cls: {task: tuple(Rule.parse(r, f"{path}: {cls}.{task}") for r in task_rules)
                   for task, task_rules in tasks.items()}
             for cls, tasks in data.get("classes", {}).items()}
    transfer = {target: {source: {str(k): str(v) for k, v in names.items()} for source, names in sources.items()}
                for target, sources in data.get("transfer", {}).items()}
    return rules, transfer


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
