"""Objects and hands as pybullet bodies for lift tests.

An object becomes one dynamic body whose collision shape is a compound of convex hulls
made from its true mesh (object frame, metres). Every closed solid of the mesh is one
hull when it is nearly convex (hull volume / solid volume below ``max_ratio``, and
no part of the hull more than :data:`MAX_BULGE` outside the solid: a gently arched
handle's hull is only a little bigger, but fills the space under the arch where a
finger goes); otherwise it is split where its structure allows an exact split:

* a tube (``primitives.tube``: rings of vertices along a path) into runs of consecutive
  rings, halving a run until each run's hull is nearly convex (by the same two tests);
* a solid of revolution (``primitives.lathe``) by cutting its (radius, height) profile
  into convex polygons and each revolved polygon into angular sectors (a cup's wall
  into wedges, its floor into one disc);
* anything else by pybullet's V-HACD (``p.vhacd``), cached by a hash of the solid.

The hulls are written as one OBJ (one ``o`` object per hull) under the cache folder
(``$JOINERY_CACHE/bodies``, else ``~/.cache/joinery/bodies``) named by a hash of the
mesh, so a mesh is decomposed once; pybullet loads such a file as a compound of hulls.
Mass is per class (:data:`OBJECT_MASS`); the centre of mass and principal inertia
come from the solids at uniform density (overlaps of solids counted twice).

A hand is loaded from its URDF as a free body; for a hand that keeps only some links
of a bigger URDF (the Panda hand of pybullet_data's arm) a hand-only URDF with those
links, the joints between them and absolute mesh paths is written to the cache first.
Every function here takes the pybullet client id of the facade that owns it.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import logging
import os
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from joinery.errors import PerceptionError

from ..mesh import Mesh, points_tensor
from ..objects import ObjectInstance
from ..primitives import lathe_triangles, tube_triangles
from .hand_spec import HandSpec

log = logging.getLogger(__name__)

OBJECT_MASS: dict[str, float] = {"screwdriver": 0.12, "cup": 0.3, "hammer": 0.6, "spoon": 0.05,
                                 "brush": 0.12, "dustpan": 0.3}
"""Mass (kg) of an object of each class; other classes get :data:`DEFAULT_MASS`."""
DEFAULT_MASS = 0.2
MAX_RATIO = 1.15
"""A piece is convex enough when its hull is at most this much bigger than the piece..."""
MAX_BULGE = 0.001
"""... and reaches at most this far (m) outside it."""
LATERAL_FRICTION = 0.8
SPINNING_FRICTION = 0.002
_VERSION = "2"
"""Bump when the decomposition changes, so that cached files are rebuilt."""


def cache_dir() -> Path:
    """``$JOINERY_CACHE/bodies``, else ``~/.cache/joinery/bodies`` (created)."""
    root = os.environ.get("JOINERY_CACHE")
    path = (Path(root) if root else Path.home() / ".cache" / "joinery") / "bodies"
    path.mkdir(parents=True, exist_ok=True)
    return path


# -- geometry -----------------------------------------------------------------
def _volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def _hull_volume(points: np.ndarray) -> float:
    try:
        return float(ConvexHull(points).volume)
    except QhullError:
        return 0.0


def _outside_reach(vertices: np.ndarray, triangles: np.ndarray) -> Callable[[np.ndarray], float]:
    """For pieces of one closed solid: how far (m) a piece's hull reaches outside the solid,
    measured at the centres and edge midpoints of the hull's facets."""
    scene = Mesh.solid(vertices, triangles).raycasting_scene()

    def reach(points: np.ndarray) -> float:
        try:
            corners = points[ConvexHull(points).simplices]
        except QhullError:
            return 0.0
        probes = np.concatenate([corners.mean(axis=1), (corners + np.roll(corners, 1, axis=1)).reshape(-1, 3) / 2])
        distance = scene.compute_signed_distance(points_tensor(probes)).numpy()
        return float(max(0.0, distance.max()))

    return reach


def _tube_layout(triangles: np.ndarray, count: int) -> tuple[int, int] | None:
    """(rings, segments) when a solid's local triangles are exactly those of ``primitives.tube``."""
    segments = int(np.sum(np.any(triangles == count - 2, axis=1)))
    if segments < 3 or (count - 2) % segments:
        return None
    rings = (count - 2) // segments
    if rings < 2 or not np.array_equal(tube_triangles(rings, segments), triangles):
        return None
    return rings, segments


def _tube_pieces(vertices: np.ndarray, rings: int, segments: int, max_ratio: float,
                 reach: Callable[[np.ndarray], float]) -> list[np.ndarray]:
    """Runs of consecutive rings (neighbouring runs share a ring), halved until nearly convex."""
    ring = vertices[: rings * segments].reshape(rings, segments, 3)
    start, end = vertices[-2], vertices[-1]

    def points(i: int, j: int) -> np.ndarray:
        extra = [start] * (i == 0) + [end] * (j == rings - 1)
        return np.vstack([ring[i: j + 1].reshape(-1, 3), *([np.array(extra)] if extra else [])])

    def volume(i: int, j: int) -> float:
        first = start if i == 0 else ring[i].mean(axis=0)
        last = end if j == rings - 1 else ring[j].mean(axis=0)
        local = np.vstack([ring[i: j + 1].reshape(-1, 3), first, last])
        return _volume(local, tube_triangles(j - i + 1, segments))

    def split(i: int, j: int) -> list[np.ndarray]:
        piece = points(i, j)
        if j - i <= 1 or (_hull_volume(piece) <= max_ratio * volume(i, j) and reach(piece) <= MAX_BULGE):
            return [piece]
        middle = (i + j) // 2
        return split(i, middle) + split(middle, j)

    return split(0, rings - 1)


def _lathe_layout(vertices: np.ndarray, triangles: np.ndarray) -> tuple[list[np.ndarray], int] | None:
    """The profile blocks (vertex indices: one axis vertex or a ring) and the segment count of a
    solid made by ``primitives.lathe`` (whose first and last vertices lie on its axis), or None."""
    segments = int(np.sum(np.any(triangles == 0, axis=1)))
    axis = vertices[-1] - vertices[0]
    if segments < 3 or np.linalg.norm(axis) < 1e-9:
        return None
    axis = axis / np.linalg.norm(axis)
    offset = vertices - vertices[0]
    radial = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
    on_axis = radial <= 1e-6 * float(np.ptp(vertices, axis=0).max())
    blocks, index = [], 0
    while index < len(vertices):
        size = 1 if on_axis[index] else segments
        if index + size > len(vertices) or (size > 1 and on_axis[index: index + size].any()):
            return None
        blocks.append(np.arange(index, index + size))
        index += size
    if not np.array_equal(lathe_triangles([np.resize(block, segments) for block in blocks]), triangles):
        return None
    return blocks, segments


def _convex_polygons(points: np.ndarray) -> list[list[int]]:
    """Cut a simple polygon (N, 2) into convex polygons (Hertel–Mehlhorn: ear clipping, then
    merging neighbours across diagonals while the union stays convex); CCW index lists.
    Straight vertices are dropped (their neighbours' hull covers them)."""
    eps = 1e-12 * float(np.ptp(points, axis=0).max()) ** 2

    def turn(i: int, j: int, k: int) -> float:
        (ax, ay), (bx, by) = points[j] - points[i], points[k] - points[i]
        return float(ax * by - ay * bx)

    def inside(m: int, i: int, j: int, k: int) -> bool:
        return turn(i, j, m) >= -eps and turn(j, k, m) >= -eps and turn(k, i, m) >= -eps

    x, y = points[:, 0], points[:, 1]
    remaining = list(range(len(points)))
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
        remaining.reverse()
    pieces: list[list[int]] = []
    while len(remaining) > 3:
        n = len(remaining)
        for e in range(n):
            i, j, k = remaining[e - 1], remaining[e], remaining[(e + 1) % n]
            bend = turn(i, j, k)
            if abs(bend) <= eps:
                del remaining[e]
                break
            if bend > 0 and not any(inside(m, i, j, k) for m in remaining if m not in (i, j, k)):
                pieces.append([i, j, k])
                del remaining[e]
                break
        else:
            raise PerceptionError(f"a lathe profile of {len(points)} points is not a simple polygon")
    if len(remaining) == 3 and abs(turn(*remaining)) > eps:
        pieces.append(remaining)

    def union(p: list[int], q: list[int]) -> list[int] | None:
        """p and q joined across an edge u→v of p that q runs v→u, or None."""
        for m in range(len(p)):
            u, v = p[m], p[(m + 1) % len(p)]
            if v in q and q[(q.index(v) + 1) % len(q)] == u:
                s = q.index(u)
                return p[: m + 1] + [q[(s + t) % len(q)] for t in range(1, len(q) - 1)] + p[m + 1:]
        return None

    def convex(polygon: list[int]) -> bool:
        n = len(polygon)
        return all(turn(polygon[m - 1], polygon[m], polygon[(m + 1) % n]) >= -eps for m in range(n))

    merged = True
    while merged:
        merged = False
        for a, b in itertools.combinations(range(len(pieces)), 2):
            joined = union(pieces[a], pieces[b])
            if joined is not None and convex(joined):
                pieces[a] = joined
                del pieces[b]
                merged = True
                break
    return pieces


def _lathe_pieces(vertices: np.ndarray, blocks: list[np.ndarray], segments: int,
                  max_ratio: float) -> list[np.ndarray]:
    """Convex profile polygons revolved whole (those on the axis) or over the fewest equal
    sectors whose hull is nearly convex."""
    axis = (vertices[-1] - vertices[0]) / np.linalg.norm(vertices[-1] - vertices[0])
    heights = [float((vertices[b[0]] - vertices[0]) @ axis) for b in blocks]
    radii = [float(np.linalg.norm(vertices[b[0]] - vertices[b].mean(axis=0))) for b in blocks]
    profile = np.stack([radii, heights], axis=1)
    sin = np.sin(2 * np.pi / segments)

    def sector(polygon: list[int], indices: np.ndarray) -> np.ndarray:
        return np.vstack([vertices[blocks[i]] if len(blocks[i]) == 1 else vertices[blocks[i][indices]]
                          for i in polygon])

    pieces = []
    for polygon in _convex_polygons(profile):
        x, y = profile[polygon, 0], profile[polygon, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        moment = abs(float(np.sum((x + x1) * (x * y1 - x1 * y)) / 6))   # ∫∫ r dA over the polygon
        if sum(radii[i] == 0 for i in polygon) >= 2:      # touches the axis along an edge: convex whole
            pieces.append(sector(polygon, np.arange(segments)))
            continue
        for count in [d for d in range(2, segments + 1) if segments % d == 0]:
            width = segments // count
            # a polygonal wedge of `width` segments holds width · sin(2π/S) · ∫∫ r dA
            if width == 1 or _hull_volume(sector(polygon, np.arange(width + 1))) <= max_ratio * width * sin * moment:
                break
        pieces += [sector(polygon, (s * width + np.arange(width + 1)) % segments) for s in range(count)]
    return pieces


def _vhacd_pieces(vertices: np.ndarray, triangles: np.ndarray, folder: Path) -> list[np.ndarray]:
    """pybullet's V-HACD on one solid (resolution 100 000), cached by a hash of the solid."""
    key = hashlib.sha256(vertices.astype("<f8").tobytes() + triangles.astype("<i8").tobytes()).hexdigest()[:20]
    source, target = folder / f"vhacd_{key}_in.obj", folder / f"vhacd_{key}.obj"
    if not target.is_file():
        _write_obj(source, [(vertices, triangles)])
        started = time.perf_counter()
        partial = target.with_suffix(f".{os.getpid()}.tmp")
        with _quiet():
            pb.vhacd(str(source), str(partial), str(folder / f"vhacd_{key}.log"), resolution=100000,
                     concavity=0.001, maxNumVerticesPerCH=64)
        partial.replace(target)
        source.unlink(missing_ok=True)
        log.info("V-HACD of a solid of %d triangles: %.2f s", len(triangles), time.perf_counter() - started)
    return [points for points, _ in _read_obj(target)]


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence C-level stdout (V-HACD prints its progress)."""
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def _write_obj(path: Path, shapes: list[tuple[np.ndarray, np.ndarray]]) -> None:
    lines, offset = [], 1
    for n, (points, triangles) in enumerate(shapes):
        lines.append(f"o piece{n}")
        lines += [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in points]
        lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in triangles]
        offset += len(points)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def _read_obj(path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    shapes: list[tuple[list, list]] = []
    offset = 1
    for line in path.read_text().splitlines():
        if line.startswith("o "):
            if shapes:
                offset += len(shapes[-1][0])
            shapes.append(([], []))
        elif line.startswith("v "):
            if not shapes:
                shapes.append(([], []))
            shapes[-1][0].append([float(v) for v in line.split()[1:4]])
        elif line.startswith("f "):
            shapes[-1][1].append([int(v.split("/")[0]) - offset for v in line.split()[1:4]])
    return [(np.array(v), np.array(f, dtype=np.int64).reshape(-1, 3)) for v, f in shapes]


# -- decomposition ----------------------------------------------------------------
@dataclass(frozen=True)
class Decomposition:
    """Convex pieces (point sets in the object frame) of a mesh, the solid of every piece
    and how each solid was treated (``hull``, ``rings``, ``sectors`` or ``vhacd``)."""

    pieces: tuple[np.ndarray, ...]
    solids: tuple[int, ...]
    methods: tuple[str, ...]


def decompose(mesh: Mesh, max_ratio: float = MAX_RATIO, folder: Path | None = None) -> Decomposition:
    """Convex decomposition of every closed solid of ``mesh`` (see the module docstring)."""
    pieces: list[np.ndarray] = []
    solids: list[int] = []
    methods: list[str] = []
    for solid in range(int(mesh.solids.max()) + 1):
        triangles = mesh.triangles[mesh.solids == solid]
        used = np.unique(triangles)
        local = np.searchsorted(used, triangles)
        vertices = mesh.vertices[used]
        volume = _volume(vertices, local)
        if volume <= 0:
            raise PerceptionError(f"solid {solid} of the mesh has volume {volume:.3g} m³: not closed and outward")
        reach = _outside_reach(vertices, local)
        if _hull_volume(vertices) <= max_ratio * volume and reach(vertices) <= MAX_BULGE:
            found, method = [vertices], "hull"
        elif (tube := _tube_layout(local, len(used))) is not None:
            found, method = _tube_pieces(vertices, *tube, max_ratio, reach), "rings"
        else:
            found, method = [], "vhacd"
            if (lathe := _lathe_layout(vertices, local)) is not None:
                try:
                    found, method = _lathe_pieces(vertices, *lathe, max_ratio), "sectors"
                except PerceptionError as error:     # a profile the polygon split cannot cut
                    log.warning("solid %d: %s; using V-HACD instead", solid, error)
            if not found:
                found = _vhacd_pieces(vertices, local, folder or cache_dir())
        pieces += found
        solids += [solid] * len(found)
        methods.append(method)
    return Decomposition(tuple(pieces), tuple(solids), tuple(methods))


def _mesh_key(mesh: Mesh, max_ratio: float) -> str:
    digest = hashlib.sha256(f"{_VERSION}:{max_ratio}".encode())
    for array in (np.round(mesh.vertices, 9).astype("<f8"), mesh.triangles.astype("<i8"), mesh.solids.astype("<i8")):
        digest.update(array.tobytes())
    return digest.hexdigest()[:24]


def body_file(mesh: Mesh, max_ratio: float = MAX_RATIO, folder: Path | None = None) -> tuple[Path, int]:
    """The OBJ of ``mesh``'s convex pieces (object frame), decomposed once and cached; with
    the number of pieces."""
    folder = folder or cache_dir()
    path = folder / f"body_{_mesh_key(mesh, max_ratio)}.obj"
    if path.is_file():
        return path, path.read_text().count("\no ") + 1
    started = time.perf_counter()
    parts = decompose(mesh, max_ratio, folder)
    shapes = []
    for points in parts.pieces:
        try:
            hull = ConvexHull(points)
        except QhullError:
            log.warning("a flat piece of %d points is left out of the body", len(points))
            continue
        kept = hull.vertices
        remap = np.full(len(points), -1)
        remap[kept] = np.arange(len(kept))
        faces = remap[hull.simplices]
        centre = points[kept].mean(axis=0)   # orient every face outward
        a, b, c = (points[kept][faces[:, i]] for i in range(3))
        flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0
        faces[flip] = faces[flip][:, ::-1]
        shapes.append((points[kept], faces))
    _write_obj(path, shapes)
    log.info("decomposed a mesh of %d solids into %d convex pieces (%s) in %.3f s", int(mesh.solids.max()) + 1,
             len(shapes), ", ".join(parts.methods), time.perf_counter() - started)
    return path, len(shapes)


# -- mass -----------------------------------------------------------------------
@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass (3,) and principal axes (3, 3: columns, a rotation) in the
    object frame, principal moments of inertia (3,) about the centre of mass (kg m²)."""

    mass: float
    centre: np.ndarray
    axes: np.ndarray
    moments: np.ndarray


def mass_properties(mesh: Mesh, mass: float) -> MassProperties:
    """Uniform-density mass properties of the mesh's solids (their volumes added up)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, i]] for i in range(3))
    volumes = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6
    volume = volumes.sum()
    centre = (volumes[:, None] * (a + b + c)).sum(axis=0) / 4 / volume
    s = a + b + c
    second = (volumes[:, None, None] / 20 * (np.einsum("ni,nj->nij", a, a) + np.einsum("ni,nj->nij", b, b)
                                             + np.einsum("ni,nj->nij", c, c) + np.einsum("ni,nj->nij", s, s))).sum(0)
    second = (second - volume * np.outer(centre, centre)) * mass / volume
    inertia = np.trace(second) * np.eye(3) - second
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return MassProperties(mass, centre, axes, np.maximum(moments, 1e-9))


# -- pybullet bodies --------------------------------------------------------------
def quaternion(rotation: np.ndarray) -> list[float]:
    """pybullet's (x, y, z, w) quaternion of a rotation matrix."""
    return [float(v) for v in Rotation.from_matrix(np.asarray(rotation, dtype=float)).as_quat()]


def transform(position: Sequence[float], orientation: Sequence[float]) -> np.ndarray:
    """4x4 pose from pybullet's position and (x, y, z, w) quaternion."""
    pose = np.eye(4)
    pose[:3, :3] = np.reshape(pb.getMatrixFromQuaternion(orientation), (3, 3))
    pose[:3, 3] = position
    return pose


@dataclass(frozen=True)
class ObjectBody:
    """An object in a client: body id, the object frame in the body's centre-of-mass frame
    (4x4), the number of convex pieces and the mass properties."""

    uid: int
    frame_in_com: np.ndarray
    pieces: int
    mass: MassProperties


def create_object(client: int, instance: ObjectInstance, pose: np.ndarray, mass: float | None = None,
                  lateral_friction: float = LATERAL_FRICTION, spinning_friction: float = SPINNING_FRICTION,
                  folder: Path | None = None) -> ObjectBody:
    """``instance`` as a dynamic body with its object frame at the world pose ``pose`` (4x4)."""
    path, pieces = body_file(instance.mesh, folder=folder)
    props = mass_properties(instance.mesh, OBJECT_MASS.get(instance.object_class, DEFAULT_MASS)
                            if mass is None else mass)
    shape = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(path), physicsClientId=client)
    if shape < 0:
        raise PerceptionError(f"pybullet cannot load the collision shape {path} of {instance.object_class} "
                              f"{instance.index}")
    com = np.eye(4)
    com[:3, :3], com[:3, 3] = props.axes, props.centre
    uid = pb.createMultiBody(props.mass, shape, -1, list(pose[:3, 3]), quaternion(pose[:3, :3]),
                             baseInertialFramePosition=list(props.centre),
                             baseInertialFrameOrientation=quaternion(props.axes), physicsClientId=client)
    pb.changeDynamics(uid, -1, localInertiaDiagonal=list(props.moments), lateralFriction=lateral_friction,
                      spinningFriction=spinning_friction, rollingFriction=0.0, physicsClientId=client)
    return ObjectBody(uid, np.linalg.inv(com), pieces, props)


def hand_urdf(spec: HandSpec, folder: Path | None = None) -> Path:
    """The URDF to load for ``spec``: its own file, or, when ``spec.links`` keeps only some
    links, a hand-only copy (those links, the joints between them, absolute mesh paths)."""
    if not spec.links:
        return spec.urdf
    try:
        root = ET.parse(spec.urdf).getroot()
    except (OSError, ET.ParseError) as error:
        raise PerceptionError(f"{spec.urdf}: cannot read the hand URDF ({error})") from error
    keep = set(spec.links)
    missing = keep - {link.get("name") for link in root.iter("link")}
    if missing:
        raise PerceptionError(f"{spec.urdf}: hand {spec.name} names links {sorted(missing)} the URDF lacks")
    robot = ET.Element("robot", name=f"{spec.name}_hand")
    for element in root:
        if element.tag == "link" and element.get("name") in keep:
            robot.append(element)
        elif element.tag == "joint" and {element.find("parent").get("link"),
                                         element.find("child").get("link")} <= keep:
            robot.append(element)
        elif element.tag == "material":
            robot.append(element)
    for mesh in robot.iter("mesh"):
        name = mesh.get("filename", "")
        relative = name.removeprefix("package://")
        mesh.set("filename", str((spec.urdf.parent / relative).resolve()))
    text = ET.tostring(robot, encoding="unicode")
    path = (folder or cache_dir()) / f"hand_{spec.name}_{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.is_file():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path


@dataclass(frozen=True)
class HandBody:
    """A hand in a client: body id, link index of every link by name (base -1), joint
    indices of ``spec.joints``, the base link frame in the base's centre-of-mass frame, the
    joint limits (J, 2), the joints' velocity limits (J,; 0 when the URDF gives none) and
    the URDF's ``mimic`` couplings (joint, joint it follows,
    multiplier), which pybullet ignores."""

    uid: int
    links: dict[str, int]
    joints: tuple[int, ...]
    frame_in_com: np.ndarray
    limits: np.ndarray
    speeds: np.ndarray
    mimics: tuple[tuple[int, int, float], ...]


def load_hand(client: int, spec: HandSpec, pose: np.ndarray, folder: Path | None = None) -> HandBody:
    """The hand as a free body with its base link frame at the world pose ``pose`` (4x4)."""
    path = hand_urdf(spec, folder)
    uid = pb.loadURDF(str(path), list(pose[:3, 3]), quaternion(pose[:3, :3]), useFixedBase=False,
                      physicsClientId=client)
    if uid < 0:
        raise PerceptionError(f"pybullet cannot load the hand URDF {path}")
    links = {pb.getBodyInfo(uid, physicsClientId=client)[0].decode(): -1}
    by_joint = {}
    for j in range(pb.getNumJoints(uid, physicsClientId=client)):
        info = pb.getJointInfo(uid, j, physicsClientId=client)
        links[info[12].decode()] = j
        by_joint[info[1].decode()] = (j, info[8], info[9], info[11])
    if spec.base_link not in links or links[spec.base_link] != -1:
        raise PerceptionError(f"{path}: hand {spec.name}'s base link {spec.base_link} is not the URDF's root")
    unknown = [j for j in spec.joints if j not in by_joint] + [t for t in spec.touch_links if t not in links]
    if unknown:
        raise PerceptionError(f"{path}: hand {spec.name} names joints or links {unknown} the URDF lacks")
    mimics = []
    for joint in ET.parse(path).getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and joint.get("name") in by_joint and mimic.get("joint") in by_joint:
            mimics.append((by_joint[joint.get("name")][0], by_joint[mimic.get("joint")][0],
                           float(mimic.get("multiplier", 1.0))))
    local = pb.getDynamicsInfo(uid, -1, physicsClientId=client)
    inertial = transform(local[3], local[4])
    return HandBody(uid, links, tuple(by_joint[j][0] for j in spec.joints), np.linalg.inv(inertial),
                    np.array([by_joint[j][1:3] for j in spec.joints]),
                    np.array([max(0.0, by_joint[j][3]) for j in spec.joints]), tuple(mimics))
