"""Procedural object families of the grasping experiments, with in-class variation.

An instance is a :class:`~perception.mesh.Mesh` in its canonical object frame
(metres, resting pose on the table: lowest point at z = 0, bounding box centred
on x = y = 0), named semantic keypoints computed from the same parameters as the
mesh, and a skeleton of links between keypoints, each spanning one mesh part.
Index 0 of a class is its canonical exemplar (mean proportions); other indices
draw size, proportions and shape (cross-section squash, taper, curvature) from
realistic ranges, deterministically per (class, index).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from joinery.errors import PerceptionError

from .mesh import Mesh
from .primitives import box, ellipsoid, lathe, tube

log = logging.getLogger(__name__)

OBJECT_CLASSES: tuple[str, ...] = ("screwdriver", "cup", "hammer", "spoon", "brush", "dustpan")
"""The families; a class's position here is its stable seed number."""


@dataclass(frozen=True)
class ObjectInstance:
    """One object: mesh, keypoints (K, 3) and skeleton, all in the object frame (metres).

    ``links`` pairs keypoint indices; ``link_parts[i]`` is the part of ``mesh.part_names``
    that link ``i`` spans; ``colours`` is the albedo (P, 3) in 0..1 of every part.
    Keypoints may lie inside the object (a cup's rim centre).
    """

    object_class: str
    index: int
    mesh: Mesh
    keypoint_names: tuple[str, ...]
    keypoints: np.ndarray
    links: tuple[tuple[int, int], ...]
    link_parts: tuple[str, ...]
    colours: np.ndarray

    def keypoint(self, name: str) -> np.ndarray:
        """The position (3,) of keypoint ``name``."""
        if name not in self.keypoint_names:
            raise PerceptionError(f"{self.object_class} has no keypoint {name!r}; "
                                  f"known: {', '.join(self.keypoint_names)}")
        return self.keypoints[self.keypoint_names.index(name)]


@dataclass(frozen=True)
class _Draw:
    """Parameter sampler: the canonical exemplar gets each mean, others a uniform draw."""

    rng: np.random.Generator
    canonical: bool

    def __call__(self, mean: float, low: float, high: float) -> float:
        return mean if self.canonical else float(self.rng.uniform(low, high))

    def choice(self, count: int) -> int:
        return 0 if self.canonical else int(self.rng.integers(count))


@dataclass(frozen=True)
class _Shape:
    """What a family builder returns: solids per part, keypoints by name, named links."""

    parts: dict[str, list[Mesh]]
    keypoints: dict[str, np.ndarray]
    links: tuple[tuple[str, str, str], ...]   # (from keypoint, to keypoint, part)


def _rounded(s: np.ndarray, length: float, flat: float) -> np.ndarray:
    """Radius factor that rounds a tube's start: ``flat`` at s = 0, 1 from s = ``length`` on."""
    u = np.clip(1 - s / length, 0, 1)
    return flat + (1 - flat) * np.sqrt(1 - u ** 2)


def _ramp(count: int, dense: float = 0.15) -> np.ndarray:
    """Parameters 0..1 with extra samples in the first ``dense`` fraction (for a rounded end)."""
    head = dense * np.sin(np.linspace(0, np.pi / 2, 6)) ** 2
    return np.concatenate([head, np.linspace(dense, 1, count)[1:]])


def _screwdriver(draw: _Draw) -> _Shape:
    """Lying on its side, axis along +x from the handle end; rests on the handle."""
    handle_length = draw(0.105, 0.09, 0.12)
    handle_radius = draw(0.014, 0.012, 0.016)
    bulge, taper, squash = draw(0.4, 0.25, 0.55), draw(0.75, 0.65, 0.85), draw(0.95, 0.8, 1.0)
    shaft_length, shaft_radius = draw(0.1, 0.06, 0.15), draw(0.003, 0.0025, 0.004)
    tip_length = draw(0.01, 0.008, 0.012)

    s = _ramp(20, 0.1)
    profile = np.interp(s, [0, bulge, 0.88, 0.92, 1], [1, 1, taper, 0.8 * taper, 0.75 * taper])
    handle = tube(np.outer(s * handle_length, [1, 0, 0]), handle_radius * profile * _rounded(s, 0.08, 0.5),
                  segments=32, squash=squash)
    shaft_end = handle_length + shaft_length
    shaft = tube([[handle_length - 0.01, 0, 0], [shaft_end, 0, 0]], shaft_radius, segments=16)
    tip_end = shaft_end + tip_length
    tip = tube([[shaft_end - 0.002, 0, 0], [tip_end, 0, 0]], [shaft_radius, 1.2 * shaft_radius],
               segments=16, squash=0.3)
    return _Shape({"handle": [handle], "shaft": [shaft], "tip": [tip]},
                  {"handle_end": np.zeros(3), "handle_shaft": np.array([handle_length, 0, 0]),
                   "shaft_tip": np.array([tip_end, 0, 0])},
                  (("handle_end", "handle_shaft", "handle"), ("handle_shaft", "shaft_tip", "shaft")))


def _cup(draw: _Draw) -> _Shape:
    """Upright open cup about z with a C handle on the +x side dipping into the wall."""
    top_radius, height = draw(0.04, 0.035, 0.045), draw(0.095, 0.08, 0.11)
    bottom_radius = top_radius * draw(0.92, 0.8, 1.0)
    wall, floor = draw(0.005, 0.004, 0.006), draw(0.006, 0.005, 0.008)
    z_top, z_bottom = height * draw(0.8, 0.72, 0.85), height * draw(0.25, 0.15, 0.35)
    reach, handle_radius = draw(0.028, 0.02, 0.035), draw(0.0055, 0.0045, 0.0065)
    handle_squash, roundness = draw(0.7, 0.5, 1.0), draw(2.5, 2.0, 4.0)

    def outer(z: float | np.ndarray) -> float | np.ndarray:
        return bottom_radius + (top_radius - bottom_radius) * z / height

    chamfer = 0.002
    body = lathe([(0, 0), (bottom_radius - chamfer, 0), (float(outer(chamfer)), chamfer), (top_radius, height),
                  (top_radius - wall, height), (float(outer(floor)) - wall, floor), (0, floor)], segments=64)
    theta = np.linspace(np.pi / 2, -np.pi / 2, 33)   # a superellipse from the top joint to the bottom one
    sin, cos = np.sin(theta), np.cos(theta)
    z = (z_top + z_bottom) / 2 + (z_top - z_bottom) / 2 * np.sign(sin) * np.abs(sin) ** (2 / roundness)
    x = outer(z) - wall / 2 + reach * np.abs(cos) ** (2 / roundness)
    path = np.stack([x, np.zeros_like(x), z], axis=1)
    handle = tube(path, handle_radius, segments=16, squash=handle_squash)
    return _Shape({"body": [body], "handle": [handle]},
                  {"base_centre": np.zeros(3), "rim_centre": np.array([0, 0, height]),
                   "handle_top": np.array([outer(z_top), 0, z_top]),
                   "handle_outer": path[len(path) // 2],
                   "handle_bottom": np.array([outer(z_bottom), 0, z_bottom])},
                  (("base_centre", "rim_centre", "body"), ("handle_top", "handle_outer", "handle"),
                   ("handle_outer", "handle_bottom", "handle"), ("handle_bottom", "base_centre", "body")))


def _hammer(draw: _Draw) -> _Shape:
    """Claw hammer lying flat: handle along +x, head across it along y (face -y, claw +y)."""
    length, width = draw(0.29, 0.25, 0.33), draw(0.016, 0.013, 0.019)
    squash, neck, bow = draw(0.7, 0.55, 0.85), draw(0.75, 0.65, 0.9), draw(0.0, -0.006, 0.006)
    head_depth, head_thickness = draw(0.03, 0.026, 0.036), draw(0.026, 0.022, 0.03)
    block_length, face_length = draw(0.05, 0.04, 0.06), draw(0.025, 0.018, 0.032)
    face_radius = 0.5 * min(head_depth, head_thickness) * draw(1.05, 0.95, 1.15)
    claw_length, curl = draw(0.045, 0.035, 0.055), draw(0.6, 0.3, 0.9)
    squash = min(squash, 0.4 * head_thickness / (width * neck))   # the neck stays inside the head

    s = _ramp(16)
    top = length + head_depth / 2 - 0.002
    path = np.stack([s * top, bow * np.sin(np.pi * s), np.zeros_like(s)], axis=1)
    flare = np.interp(s, [0, 0.2, 0.85, 1], [1.1, 1.0, neck, neck])
    handle = tube(path, width * flare * _rounded(s, 0.05, 0.7), segments=24, squash=squash)

    centre = np.array([length, 0, 0])
    block = box((head_depth, block_length, head_thickness), centre)
    face_y = -block_length / 2 - face_length
    face = tube(centre + np.outer([-block_length / 2 + 0.002, face_y + 0.002, face_y], [0, 1, 0]),
                face_radius * np.array([1, 1, 0.9]), segments=32)
    a = np.linspace(0, curl, 10)
    arc = claw_length / curl * np.stack([np.cos(a) - 1, np.sin(a), np.zeros_like(a)], axis=1)
    claw_path = centre + [0, block_length / 2 - 0.003, 0] + arc
    claw = tube(claw_path, 0.45 * head_depth * np.linspace(1, 0.3, len(a)), segments=16,
                squash=0.95 * head_thickness / head_depth)
    return _Shape({"handle": [handle], "head": [block, face, claw]},
                  {"handle_end": np.zeros(3), "head_centre": centre,
                   "face": centre + [0, face_y, 0], "claw": claw_path[-1]},
                  (("handle_end", "head_centre", "handle"), ("head_centre", "face", "head"),
                   ("head_centre", "claw", "head")))


def _spoon(draw: _Draw) -> _Shape:
    """Lying flat: handle along +x from its end, rising in an arch to the bowl's rear."""
    handle_length = draw(0.12, 0.1, 0.14)
    end_radius, neck_radius = draw(0.0065, 0.0055, 0.0075), draw(0.0035, 0.003, 0.004)
    squash, taper, arch = draw(0.3, 0.25, 0.35), draw(1.0, 0.6, 1.6), draw(0.004, 0.0, 0.008)
    bowl = np.array([draw(0.024, 0.02, 0.0275), draw(0.017, 0.014, 0.019), draw(0.006, 0.005, 0.008)])

    s = _ramp(20, 0.12)
    end_z = -bowl[2] + squash * end_radius
    z = end_z * (1 - s) + arch * np.sin(np.pi * s)
    radius = neck_radius + (end_radius - neck_radius) * (1 - np.clip((s - 0.12) / 0.88, 0, 1)) ** taper
    path = np.stack([s * handle_length, np.zeros_like(s), z], axis=1)
    path = np.vstack([path, [handle_length + 0.25 * bowl[0], 0, 0]])
    radius = np.append(radius * _rounded(s, 0.12, 0.6), neck_radius)
    handle = tube(path, radius, segments=24, squash=squash)
    centre = np.array([handle_length + bowl[0], 0, 0])
    return _Shape({"handle": [handle], "bowl": [ellipsoid(tuple(bowl), tuple(centre))]},
                  {"handle_end": path[0], "neck": np.array([handle_length, 0, 0]),
                   "bowl_tip": centre + [bowl[0], 0, 0]},
                  (("handle_end", "neck", "handle"), ("neck", "bowl_tip", "bowl")))


def _brush(draw: _Draw) -> _Shape:
    """Dish brush lying flat on its bristles, handle along +x sloping down to touch the table."""
    handle_length, radius = draw(0.15, 0.12, 0.18), draw(0.011, 0.009, 0.013)
    squash, taper, arch = draw(0.6, 0.45, 0.8), draw(0.75, 0.6, 0.9), draw(0.006, -0.004, 0.012)
    head = np.array([draw(0.03, 0.025, 0.036), draw(0.024, 0.02, 0.028), draw(0.011, 0.009, 0.013)])
    bristle_length, footprint = draw(0.018, 0.014, 0.022), draw(0.62, 0.55, 0.68)

    centre = np.array([handle_length + head[0], 0, head[2] + bristle_length])
    s = _ramp(16)
    end_z = squash * radius
    z = end_z + (centre[2] - end_z) * s + arch * np.sin(np.pi * s)
    path = np.stack([s * handle_length, np.zeros_like(s), z], axis=1)
    path = np.vstack([path, [centre[0] - 0.4 * head[0], 0, centre[2]]])
    radii = radius * np.interp(s, [0, 0.7, 1], [1, 1, taper]) * _rounded(s, 0.06, 0.6)
    handle = tube(path, np.append(radii, radius * taper), segments=24, squash=squash)
    bristle_size = (2 * footprint * head[0], 2 * footprint * head[1], head[2] + bristle_length)
    bristles = box(bristle_size, (centre[0], 0, bristle_size[2] / 2))
    return _Shape({"handle": [handle], "head": [ellipsoid(tuple(head), tuple(centre))],
                   "bristles": [bristles]},
                  {"handle_end": path[0], "handle_head": centre - [head[0], 0, 0],
                   "head_tip": centre + [head[0], 0, 0]},
                  (("handle_end", "handle_head", "handle"), ("handle_head", "head_tip", "head")))


def _dustpan(draw: _Draw) -> _Shape:
    """Resting on its pan bottom, open front lip at +x, handle leaving the back wall along -x."""
    width, depth, plate = draw(0.23, 0.2, 0.26), draw(0.21, 0.18, 0.24), draw(0.0035, 0.003, 0.004)
    wall_height = draw(0.065, 0.05, 0.08)
    side_height, side_depth = draw(0.85, 0.7, 0.95), draw(0.75, 0.55, 0.95)   # fractions of height, depth
    handle_length, radius = draw(0.13, 0.1, 0.16), draw(0.012, 0.01, 0.014)
    squash, rise, mount = draw(0.75, 0.55, 1.0), np.radians(draw(12, 4, 20)), draw(0.6, 0.45, 0.65)

    flange = 0.001   # the plate overhangs the walls, so no faces of two solids coincide
    back_x, side_y = -depth / 2 + flange + plate / 2, width / 2 - flange - plate / 2
    bottom = box((depth, width, plate), (0, 0, plate / 2))
    back = box((plate, 2 * side_y, wall_height - plate / 2), (back_x, 0, (wall_height + plate / 2) / 2))
    side_length, side_top = side_depth * depth, side_height * wall_height
    sides = [box((side_length, plate, side_top - plate / 2),
                 (back_x + side_length / 2, sign * side_y, (side_top + plate / 2) / 2)) for sign in (1, -1)]

    mount_z, straight = mount * wall_height, 0.015
    t = np.linspace(0, handle_length - straight, 7)[:, None]
    path = np.vstack([[back_x, 0, mount_z],
                      [back_x - straight, 0, mount_z] + t * [-np.cos(rise), 0, np.sin(rise)]])
    radii = radius * _rounded(1 - np.linspace(0, 1, len(path)), 0.15, 0.8)
    handle = tube(path, radii, segments=24, squash=squash)
    front = depth / 2
    return _Shape({"pan": [bottom, back, *sides], "handle": [handle]},
                  {"handle_end": path[-1], "handle_pan": np.array([back_x - plate / 2, 0, mount_z]),
                   "pan_front": np.array([front, 0, plate / 2]),
                   "front_left": np.array([front, width / 2, plate / 2]),
                   "front_right": np.array([front, -width / 2, plate / 2])},
                  (("handle_end", "handle_pan", "handle"), ("handle_pan", "pan_front", "pan"),
                   ("pan_front", "front_left", "pan"), ("pan_front", "front_right", "pan")))


_BUILDERS: dict[str, Callable[[_Draw], _Shape]] = {
    "screwdriver": _screwdriver, "cup": _cup, "hammer": _hammer,
    "spoon": _spoon, "brush": _brush, "dustpan": _dustpan,
}

_PALETTES: dict[str, dict[str, tuple[tuple[float, float, float], ...]]] = {
    "screwdriver": {"handle": ((0.8, 0.1, 0.1), (0.95, 0.75, 0.1), (0.1, 0.3, 0.8), (0.1, 0.1, 0.1)),
                    "shaft": ((0.7, 0.7, 0.72),), "tip": ((0.55, 0.55, 0.58),)},
    "cup": {"body": ((0.92, 0.92, 0.9), (0.15, 0.35, 0.7), (0.75, 0.15, 0.15), (0.2, 0.55, 0.3)),
            "handle": ((0.92, 0.92, 0.9), (0.15, 0.35, 0.7), (0.75, 0.15, 0.15), (0.2, 0.55, 0.3))},
    "hammer": {"handle": ((0.65, 0.45, 0.25), (0.9, 0.75, 0.1), (0.12, 0.12, 0.12), (0.7, 0.1, 0.1)),
               "head": ((0.3, 0.3, 0.32), (0.45, 0.45, 0.48))},
    "spoon": {"handle": ((0.75, 0.75, 0.78), (0.9, 0.9, 0.88), (0.6, 0.4, 0.2)),
              "bowl": ((0.75, 0.75, 0.78), (0.9, 0.9, 0.88), (0.6, 0.4, 0.2))},
    "brush": {"handle": ((0.1, 0.5, 0.2), (0.8, 0.2, 0.2), (0.2, 0.3, 0.8), (0.65, 0.45, 0.25)),
              "head": ((0.1, 0.5, 0.2), (0.8, 0.2, 0.2), (0.2, 0.3, 0.8), (0.65, 0.45, 0.25)),
              "bristles": ((0.95, 0.95, 0.9), (0.2, 0.2, 0.2))},
    "dustpan": {"pan": ((0.2, 0.3, 0.7), (0.8, 0.2, 0.2), (0.3, 0.3, 0.3), (0.9, 0.7, 0.1)),
                "handle": ((0.2, 0.3, 0.7), (0.8, 0.2, 0.2), (0.1, 0.1, 0.1))},
}
"""Albedo schemes per part; one scheme number picks every part's colour (modulo its palette)."""


def make_instance(object_class: str, index: int) -> ObjectInstance:
    """Instance ``index`` of ``object_class``, deterministic for (class, index).

    The parameters come from ``np.random.default_rng([class number, index])``, the class
    number being its position in :data:`OBJECT_CLASSES`; index 0 is the canonical exemplar.
    """
    if object_class not in _BUILDERS:
        raise PerceptionError(f"unknown object class {object_class!r}; known: {', '.join(OBJECT_CLASSES)}")
    if index < 0:
        raise PerceptionError(f"{object_class} instance index {index} is negative; indices are 0, 1, 2, ...")
    draw = _Draw(np.random.default_rng([OBJECT_CLASSES.index(object_class), index]), index == 0)
    shape = _BUILDERS[object_class](draw)
    mesh = Mesh.from_parts(shape.parts)
    low, high = mesh.bounds()
    offset = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    mesh = Mesh(mesh.vertices - offset, mesh.triangles, mesh.parts, mesh.solids, mesh.part_names)
    names = tuple(shape.keypoints)
    keypoints = np.array([shape.keypoints[n] for n in names], dtype=float) - offset
    scheme = draw.choice(4)
    palettes = _PALETTES[object_class]
    colours = np.array([palettes[p][scheme % len(palettes[p])] for p in mesh.part_names])
    if not draw.canonical:
        colours = np.clip(colours + draw.rng.uniform(-0.04, 0.04, colours.shape), 0, 1)
    links = tuple((names.index(a), names.index(b)) for a, b, _ in shape.links)
    log.debug("%s %d: %d triangles, %d solids, extent %s m", object_class, index, len(mesh.triangles),
              int(mesh.solids.max()) + 1, np.round(mesh.bounds()[1] - mesh.bounds()[0], 3))
    return ObjectInstance(object_class, index, mesh, names, keypoints, links,
                          tuple(part for _, _, part in shape.links), colours)
