"""A hand for grasp synthesis (thesis 4.6.4): a URDF's kinematic tree and collision shapes in numpy.

The URDF is read with ``xml.etree``; only the links of the hand are kept (``spec.links``, or
every link below ``spec.base_link``), rooted at the base link, whose frame is the hand's frame
("base frame"). Collision shapes are boxes, cylinders (along their z axis), spheres, capsules
and meshes (OBJ or STL, reduced to their convex hull); every shape is stored in its link's
frame. Forward kinematics is vectorised over configurations, and so is the contact test of
Algorithm 1: a cloud point touches a link when it lies inside one of the link's collision
shapes. Mesh files are found like pybullet does: ``package://a/b.obj`` and relative names
against the URDF's folder (then, for ``package://``, without the package name and beside the
folders above). Lengths in metres, angles in radians, poses are 4x4 homogeneous matrices.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from joinery.errors import PerceptionError

from .hand_spec import HandSpec, load_hand_spec

log = logging.getLogger(__name__)

MOVING = ("revolute", "continuous", "prismatic")
"""The joint types a hand may actuate; ``fixed`` joints are rigid."""


@dataclass(frozen=True)
class _Shape:
    """One collision shape in its link's frame.

    ``kind`` is ``box`` or ``mesh`` (a convex polytope: ``planes`` (F, 4) with n·x + d <= 0
    inside and ``vertices`` (V, 3)), ``sphere`` (``centre``, ``radius``), ``cylinder`` or
    ``capsule`` (``centre``, unit ``axis``, ``radius``, ``half_length``: half the length of the
    cylinder, or of the capsule's segment). ``bound`` is the radius of a sphere about ``centre``
    holding the shape.
    """

    kind: str
    centre: np.ndarray
    bound: float
    planes: np.ndarray | None = None
    vertices: np.ndarray | None = None
    axis: np.ndarray | None = None
    radius: float = 0.0
    half_length: float = 0.0

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points (M, 3), in the link frame, lie inside the shape grown by ``margin`` (M,)."""
        if self.planes is not None:
            # the bounding box's six planes first, then the faces a block at a time on the points left
            alive = np.flatnonzero(np.all(np.abs(points - self.centre) <= self.half + margin, axis=1))
            for start in range(0, len(self.planes), 16):
                if not alive.size:
                    break
                block = self.planes[start:start + 16]
                alive = alive[np.all(points[alive] @ block[:, :3].T <= margin - block[:, 3], axis=1)]
            result = np.zeros(len(points), dtype=bool)
            result[alive] = True
            return result
        offset = points - self.centre
        if self.kind == "sphere":
            return np.einsum("ij,ij->i", offset, offset) <= (self.radius + margin) ** 2
        along = offset @ self.axis
        if self.kind == "capsule":
            offset = offset - np.clip(along, -self.half_length, self.half_length)[:, None] * self.axis
            return np.einsum("ij,ij->i", offset, offset) <= (self.radius + margin) ** 2
        radial = np.einsum("ij,ij->i", offset, offset) - along**2
        return (np.abs(along) <= self.half_length + margin) & (radial <= (self.radius + margin) ** 2)

    @cached_property
    def half(self) -> np.ndarray:
        """Half the size of the polytope's axis-aligned bounds in the link frame, about ``centre``."""
        return np.max(np.abs(self.vertices - self.centre), axis=0)

    def support(self, directions: np.ndarray) -> np.ndarray:
        """max over the shape of u·x for unit directions u (S, 3) in the link frame (S,)."""
        if self.vertices is not None:
            return np.max(directions @ self.vertices.T, axis=1)
        centre = directions @ self.centre
        if self.kind == "sphere":
            return centre + self.radius
        along = directions @ self.axis
        if self.kind == "capsule":
            return centre + self.half_length * np.abs(along) + self.radius
        return centre + self.half_length * np.abs(along) + self.radius * np.sqrt(np.clip(1 - along**2, 0, None))

    def farthest(self, points: np.ndarray) -> np.ndarray:
        """The largest distance from each point (S, 3), in the link frame, to the shape (S,)."""
        if self.vertices is not None:
            return np.max(np.linalg.norm(points[:, None, :] - self.vertices, axis=2), axis=1)
        offset = points - self.centre
        if self.kind == "sphere":
            return np.linalg.norm(offset, axis=1) + self.radius
        along = offset @ self.axis
        if self.kind == "capsule":
            return np.sqrt((np.abs(along) + self.half_length) ** 2
                           + np.einsum("ij,ij->i", offset, offset) - along**2) + self.radius
        radial = np.sqrt(np.clip(np.einsum("ij,ij->i", offset, offset) - along**2, 0, None))
        return np.sqrt((np.abs(along) + self.half_length) ** 2 + (radial + self.radius) ** 2)

    def outline(self, count: int = 24) -> np.ndarray:
        """Points on the shape's boundary for drawing (V, 3), in the link frame."""
        if self.vertices is not None:
            return self.vertices
        angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
        circle = np.stack([np.cos(angles), np.sin(angles), np.zeros(count)], axis=1)
        if self.kind == "sphere":
            rings = [circle, circle[:, [0, 2, 1]], circle[:, [2, 0, 1]]]
            return self.centre + self.radius * np.concatenate(rings)
        rotation = _rotation_from_z(self.axis)
        ring = self.radius * circle @ rotation.T
        ends = [self.centre + sign * self.half_length * self.axis for sign in (-1, 1)]
        rims = [end + ring for end in ends]
        if self.kind == "capsule":
            rims += [(ends[0] - self.radius * self.axis)[None], (ends[1] + self.radius * self.axis)[None]]
        return np.concatenate(rims)


@dataclass(frozen=True)
class _Joint:
    """A URDF joint: ``origin`` (parent link to joint frame), unit ``axis`` in the joint frame,
    ``index`` into the hand's actuated joints (None: held at zero)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float]
    index: int | None


# --------------------------------------------------------------------------- small geometry

def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()


def _rotation_from_z(axis: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis onto unit ``axis``."""
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(axis, x), axis], axis=1)


def _axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations (S, 3, 3) by ``angles`` (S,) about unit ``axis``."""
    return Rotation.from_rotvec(np.asarray(angles, dtype=float)[:, None] * axis).as_matrix().reshape(-1, 3, 3)


# --------------------------------------------------------------------------- URDF reading

class _Reader:
    """Reads one URDF: numbers, origins, geometry and mesh files, with errors naming the element."""

    def __init__(self, urdf: Path):
        self.urdf = urdf
        if not urdf.is_file():
            raise PerceptionError(f"URDF {urdf} does not exist")
        try:
            self.root = ET.parse(urdf).getroot()
        except ET.ParseError as error:
            raise PerceptionError(f"{urdf}: cannot parse the URDF ({error})") from error
        if self.root.tag != "robot":
            raise PerceptionError(f"{urdf}: the root element is <{self.root.tag}>, not <robot>")

    def fail(self, where: str, what: str) -> PerceptionError:
        return PerceptionError(f"{self.urdf}: {where}: {what}")

    def numbers(self, element: ET.Element | None, attribute: str, count: int, default: list[float] | None,
                where: str) -> np.ndarray:
        text = None if element is None else element.get(attribute)
        if text is None:
            if default is None:
                raise self.fail(where, f"missing attribute {attribute!r}")
            return np.asarray(default, dtype=float)
        try:
            values = np.asarray([float(v) for v in text.split()], dtype=float)
        except ValueError:
            values = np.zeros(0)
        if values.size == 1 and count == 3 and attribute == "scale":
            values = np.repeat(values, 3)
        if values.size != count or not np.all(np.isfinite(values)):
            raise self.fail(where, f"{attribute}={text!r} is not {count} number(s)")
        return values

    def origin(self, element: ET.Element, where: str) -> np.ndarray:
        origin = element.find("origin")
        pose = np.eye(4)
        pose[:3, :3] = _rpy(*self.numbers(origin, "rpy", 3, [0, 0, 0], f"{where} <origin>"))
        pose[:3, 3] = self.numbers(origin, "xyz", 3, [0, 0, 0], f"{where} <origin>")
        return pose

    def mesh_file(self, filename: str, where: str) -> Path:
        base = self.urdf.parent
        tries: list[Path] = []
        if filename.startswith("file://"):
            tries.append(Path(filename.removeprefix("file://")))
        elif filename.startswith("package://"):
            rest = Path(filename.removeprefix("package://"))
            tries.append(base / rest)
            inside = Path(*rest.parts[1:]) if len(rest.parts) > 1 else rest
            tries += [folder / rest for folder in base.parents] + [base / inside]
        else:
            tries.append(base / filename)
        for path in tries:
            if path.is_file():
                return path
        raise self.fail(where, f"mesh {filename!r} not found (looked at {tries[0]})")

    def shape(self, collision: ET.Element, where: str) -> _Shape:
        geometry = collision.find("geometry")
        if geometry is None or len(geometry) == 0:
            raise self.fail(where, "<collision> without a <geometry>")
        element = geometry[0]
        kind, where = element.tag, f"{where} <{element.tag}>"
        pose = self.origin(collision, where)
        rotation, shift = pose[:3, :3], pose[:3, 3]
        if kind == "box":
            half = self.numbers(element, "size", 3, None, where) / 2
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            normals = np.concatenate([np.eye(3), -np.eye(3)])
            planes = np.concatenate([normals, -np.concatenate([half, half])[:, None]], axis=1)
            return _polytope("box", corners, planes, rotation, shift)
        if kind in ("cylinder", "capsule"):
            radius = float(self.numbers(element, "radius", 1, None, where)[0])
            length = float(self.numbers(element, "length", 1, None, where)[0])
            bound = np.hypot(radius, length / 2) if kind == "cylinder" else radius + length / 2
            return _Shape(kind, shift, float(bound), axis=rotation[:, 2].copy(), radius=radius,
                          half_length=length / 2)
        if kind == "sphere":
            radius = float(self.numbers(element, "radius", 1, None, where)[0])
            return _Shape("sphere", shift, radius, radius=radius)
        if kind == "mesh":
            filename = element.get("filename")
            if not filename:
                raise self.fail(where, "missing attribute 'filename'")
            scale = self.numbers(element, "scale", 3, [1, 1, 1], where)
            vertices = _mesh_vertices(self.mesh_file(filename, where)) * scale
            try:
                hull = ConvexHull(vertices)
            except (QhullError, ValueError) as error:
                raise self.fail(where, f"mesh {filename!r} has no convex hull with volume ({error})") from error
            planes = np.unique(np.round(hull.equations, 12), axis=0)
            return _polytope("mesh", vertices[hull.vertices], planes, rotation, shift)
        raise self.fail(where, "unsupported collision geometry (box, cylinder, sphere, capsule or mesh)")


def _polytope(kind: str, vertices: np.ndarray, planes: np.ndarray, rotation: np.ndarray,
              shift: np.ndarray) -> _Shape:
    """A convex polytope given in its collision frame, moved into the link frame."""
    vertices = vertices @ rotation.T + shift
    normals = planes[:, :3] @ rotation.T
    planes = np.concatenate([normals, (planes[:, 3] - normals @ shift)[:, None]], axis=1)
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    bound = float(np.max(np.linalg.norm(vertices - centre, axis=1)))
    return _Shape(kind, centre, bound, planes=planes, vertices=vertices)


def _mesh_vertices(path: Path) -> np.ndarray:
    """The vertices (V, 3) of an OBJ file (``v x y z`` lines) or an STL file (binary or ASCII)."""
    data = path.read_bytes()
    suffix = path.suffix.lower()
    if suffix == ".obj":
        rows = [line.split()[1:4] for line in data.decode("utf-8", "replace").splitlines() if line.startswith("v ")]
    elif suffix == ".stl":
        if data[:5].lower() == b"solid" and b"vertex" in data[:1000]:
            rows = [line.split()[1:4] for line in data.decode("utf-8", "replace").splitlines()
                    if line.strip().startswith("vertex")]
        else:
            count = int(np.frombuffer(data[80:84], dtype="<u4")[0]) if len(data) >= 84 else 0
            facets = np.frombuffer(data[84:84 + 50 * count], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                                                               ("a", "<u2")]))
            return facets["v"].reshape(-1, 3).astype(float)
    else:
        raise PerceptionError(f"{path}: unsupported mesh format {suffix!r} (OBJ or STL)")
    try:
        return np.asarray(rows, dtype=float).reshape(-1, 3)
    except ValueError as error:
        raise PerceptionError(f"{path}: cannot read the mesh's vertices ({error})") from error


# --------------------------------------------------------------------------- the hand

class Hand:
    """A hand of a :class:`HandSpec`: kinematics and collision shapes of its URDF, in numpy.

    Joint positions ``q`` are (J,) or (S, J) in the order of ``spec.joints``; poses are in the
    base frame (``spec.base_link``) unless said otherwise.
    """

    def __init__(self, spec: HandSpec, links: tuple[str, ...], joints: tuple[_Joint, ...],
                 shapes: dict[str, tuple[_Shape, ...]], limits: np.ndarray):
        self._spec, self._links, self._joints, self._shapes, self._limits = spec, links, joints, shapes, limits

    @classmethod
    def load(cls, name_or_path: str | Path) -> Hand:
        """A shipped hand by name (``panda``, ``three_finger``) or a hand YAML file."""
        return cls.from_spec(load_hand_spec(name_or_path))

    @classmethod
    def from_spec(cls, spec: HandSpec) -> Hand:
        """Read the spec's URDF: keep the hand's links, check the spec against them.

        Raises PerceptionError naming the URDF (and the element) for a URDF that is missing or
        unparsable, a base, touch, primary or kept link or a joint the URDF lacks, a touch link
        without collision geometry, an unsupported geometry or joint type, a missing mesh.
        """
        reader = _Reader(spec.urdf)
        root, urdf = reader.root, spec.urdf
        if not spec.touch_links:
            raise PerceptionError(f"hand {spec.name!r}: no touch links (a hand needs touch links and eigengrasps)")
        if not spec.eigengrasps:
            raise PerceptionError(f"hand {spec.name!r}: no eigengrasps (a hand needs touch links and eigengrasps)")
        elements = {e.get("name"): e for e in root.findall("link")}
        joint_elements = {e.get("name"): e for e in root.findall("joint")}
        children: dict[str, list[ET.Element]] = {}
        for element in joint_elements.values():
            parent, child = element.find("parent"), element.find("child")
            if parent is None or child is None:
                raise reader.fail(f"<joint name={element.get('name')!r}>", "needs a <parent> and a <child>")
            children.setdefault(parent.get("link", ""), []).append(element)
        named = {"base_link": [spec.base_link], "primary_link": [spec.primary_link],
                 "touch link": list(spec.touch_links), "kept link": list(spec.links)}
        for role, names in named.items():
            for name in names:
                if name not in elements:
                    raise PerceptionError(f"{urdf}: {role} {name!r} of hand {spec.name!r} is not a link of the "
                                          f"URDF (links: {', '.join(sorted(elements))})")
        for name in spec.joints:
            if name not in joint_elements:
                raise PerceptionError(f"{urdf}: joint {name!r} of hand {spec.name!r} is not a joint of the URDF "
                                      f"(joints: {', '.join(sorted(joint_elements))})")
        kept = set(spec.links) | {spec.base_link} if spec.links else None
        links, joints, order = [spec.base_link], [], [spec.base_link]
        while order:  # breadth first from the base link: parents before children
            for element in children.get(order.pop(0), []):
                child = element.find("child").get("link", "")
                if kept is not None and child not in kept:
                    continue
                if child in links:
                    raise reader.fail(f"<joint name={element.get('name')!r}>",
                                      f"link {child!r} is reached twice (the links must form a tree)")
                joints.append(cls._joint(reader, element, spec))
                links.append(child)
                order.append(child)
        missing = [name for name in (*spec.links, *spec.touch_links) if name not in links]
        if missing:
            raise PerceptionError(f"{urdf}: link(s) {', '.join(missing)} of hand {spec.name!r} do not hang below "
                                  f"base_link {spec.base_link!r} through the kept links")
        moved = {joint.name for joint in joints}
        for name in spec.joints:
            if name not in moved:
                raise PerceptionError(f"{urdf}: joint {name!r} of hand {spec.name!r} moves no link below "
                                      f"{spec.base_link!r}")
        shapes = {}
        for name in links:
            collisions = elements[name].findall("collision")
            shapes[name] = tuple(reader.shape(c, f"<link name={name!r}> <collision> {i}")
                                 for i, c in enumerate(collisions))
        for name in spec.touch_links:
            if not shapes[name]:
                raise PerceptionError(f"{urdf}: touch link {name!r} of hand {spec.name!r} has no collision geometry")
        by_index = {joint.index: joint for joint in joints if joint.index is not None}
        limits = np.array([by_index[i].limits for i in range(len(spec.joints))], dtype=float).reshape(-1, 2)
        hand = cls(spec, tuple(links), tuple(joints), shapes, limits)
        log.info("hand %s: %d links (%d with collision shapes), %d actuated joints from %s", spec.name, len(links),
                 len(hand.collision_links), len(spec.joints), urdf.name)
        return hand

    @staticmethod
    def _joint(reader: _Reader, element: ET.Element, spec: HandSpec) -> _Joint:
        name, kind = element.get("name", ""), element.get("type", "")
        where = f"<joint name={name!r}>"
        if kind not in (*MOVING, "fixed"):
            raise reader.fail(where, f"unsupported joint type {kind!r} (fixed, revolute, continuous, prismatic)")
        index = spec.joints.index(name) if name in spec.joints else None
        if index is not None and kind == "fixed":
            raise reader.fail(where, f"hand {spec.name!r} actuates it, but it is fixed")
        if index is None and kind in MOVING:
            log.warning("%s: %s %s is not one of hand %s's joints: held at 0", reader.urdf, kind, name, spec.name)
        axis = reader.numbers(element.find("axis"), "xyz", 3, [1, 0, 0], f"{where} <axis>")
        if kind in MOVING:
            if np.linalg.norm(axis) < 1e-12:
                raise reader.fail(f"{where} <axis>", "the axis is zero")
            axis = axis / np.linalg.norm(axis)
        limits = (-np.inf, np.inf)
        if kind in ("revolute", "prismatic"):
            limit = element.find("limit")
            if limit is None:
                raise reader.fail(where, f"a {kind} joint needs a <limit>")
            lower = reader.numbers(limit, "lower", 1, [0], f"{where} <limit>")[0]
            upper = reader.numbers(limit, "upper", 1, [0], f"{where} <limit>")[0]
            limits = (float(lower), float(upper))
        return _Joint(name, kind, element.find("parent").get("link", ""), element.find("child").get("link", ""),
                      reader.origin(element, where), axis, limits, index)

    # ------------------------------------------------------------------ description

    @property
    def spec(self) -> HandSpec:
        return self._spec

    @property
    def links(self) -> tuple[str, ...]:
        """The hand's links, base link first, parents before children."""
        return self._links

    @property
    def collision_links(self) -> tuple[str, ...]:
        """The links with collision shapes (the touch links and e.g. the palm)."""
        return tuple(name for name in self._links if self._shapes[name])

    @property
    def limits(self) -> np.ndarray:
        """Lower and upper limit of each actuated joint (J, 2); ±inf for continuous joints."""
        return self._limits.copy()

    def link_vertices(self, link: str) -> np.ndarray:
        """Boundary points of the link's collision shapes (V, 3) in the link frame, for drawing:
        hull vertices, box corners, cylinder rims, sphere great circles; (0, 3) without shapes."""
        shapes = self._link_shapes(link, need_shapes=False)
        return np.concatenate([s.outline() for s in shapes]) if shapes else np.zeros((0, 3))

    # ------------------------------------------------------------------ kinematics

    def joint_positions(self, eigengrasp: int, amplitudes: float | np.ndarray) -> np.ndarray:
        """q = open + a · e for amplitudes a (scalar or (S,)), clipped to the limits: (J,) or (S, J)."""
        if not 0 <= eigengrasp < len(self._spec.eigengrasps):
            raise PerceptionError(f"hand {self._spec.name!r} has {len(self._spec.eigengrasps)} eigengrasp(s), "
                                  f"not {eigengrasp}")
        q = self._spec.joint_positions(eigengrasp, amplitudes)
        return np.clip(q, self._limits[:, 0], self._limits[:, 1])

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Each link's pose (4, 4) in the base frame at joint positions q (J,)."""
        return {name: pose[0] for name, pose in self.link_poses_batch(np.asarray(q, dtype=float)[None]).items()}

    def link_poses_batch(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Each link's pose (S, 4, 4) in the base frame at S joint configurations q (S, J)."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != len(self._spec.joints):
            raise PerceptionError(f"hand {self._spec.name!r}: joint positions must be (S, {len(self._spec.joints)}),"
                                  f" got {q.shape}")
        count = len(q)
        poses = {self._spec.base_link: np.broadcast_to(np.eye(4), (count, 4, 4)).copy()}
        for joint in self._joints:
            parent = poses[joint.parent] @ joint.origin
            if joint.index is None:
                poses[joint.child] = parent
                continue
            motion = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
            value = q[:, joint.index]
            if joint.kind == "prismatic":
                motion[:, :3, 3] = value[:, None] * joint.axis
            else:
                motion[:, :3, :3] = _axis_rotations(joint.axis, value)
            poses[joint.child] = parent @ motion
        return poses

    def primary_contact(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The primary link's pad point and outward pad normal in the base frame at q:
        (3,) and (3,) for q (J,), (S, 3) and (S, 3) for q (S, J)."""
        q = np.asarray(q, dtype=float)
        pose = self.link_poses_batch(np.atleast_2d(q))[self._spec.primary_link]
        point = pose[:, :3, :3] @ self._spec.primary_point + pose[:, :3, 3]
        normal = pose[:, :3, :3] @ self._spec.primary_normal
        return (point[0], normal[0]) if q.ndim == 1 else (point, normal)

    # ------------------------------------------------------------------ contact

    def touching(self, link: str, points: np.ndarray, poses: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points lie inside the link's collision shapes at each of S link poses: (S, N) bool.

        ``points`` (N, 3) or (S, N, 3) in the base frame; ``poses`` (S, 4, 4) the link's poses in the
        base frame (from :meth:`link_poses_batch`). ``margin`` (m) grows every shape (for boxes and
        hulls each face plane moves out by it); the boundary counts as inside.
        """
        shapes = self._link_shapes(link)
        poses = np.asarray(poses, dtype=float)
        points = np.asarray(points, dtype=float)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or points.shape[-1:] != (3,) or points.ndim not in (2, 3) \
                or (points.ndim == 3 and len(points) != len(poses)):
            raise PerceptionError(f"touching({link!r}): points must be (N, 3) or (S, N, 3) and poses (S, 4, 4), "
                                  f"got {points.shape} and {poses.shape}")
        rotations, shifts = poses[:, :3, :3], poses[:, :3, 3]
        inside = np.zeros((len(poses), points.shape[-2]), dtype=bool)
        for piece in shapes:
            # first the shape's bounding sphere, in the base frame, without moving every point
            centres = rotations @ piece.centre + shifts
            if points.ndim == 2:
                gap = (np.einsum("ij,ij->i", points, points)[None] - 2 * centres @ points.T
                       + np.einsum("ij,ij->i", centres, centres)[:, None])
            else:
                gap = np.sum((points - centres[:, None]) ** 2, axis=2)
            pose_index, point_index = np.nonzero((gap <= (piece.bound + margin) ** 2 + 1e-12) & ~inside)
            if not pose_index.size:
                continue
            chosen = points[point_index] if points.ndim == 2 else points[pose_index, point_index]
            # p_link = Rᵀ (p − t), written for row vectors: (p − t) R
            local = np.einsum("ki,kij->kj", chosen - shifts[pose_index], rotations[pose_index])
            inside[pose_index, point_index] = piece.contains(local, margin)
        return inside

    def _link_shapes(self, link: str, need_shapes: bool = True) -> tuple[_Shape, ...]:
        if link not in self._shapes:
            raise PerceptionError(f"hand {self._spec.name!r} has no link {link!r} (links: {', '.join(self._links)})")
        if need_shapes and not self._shapes[link]:
            raise PerceptionError(f"hand {self._spec.name!r}: link {link!r} has no collision geometry")
        return self._shapes[link]

    # ------------------------------------------------------------------ extent

    def reach(self) -> float:
        """A radius (m) about the primary pad point holding every collision shape at every amplitude
        of every eigengrasp (sampled at 4 × closing_steps + 1 amplitudes), both when the base stays
        where the open hand was placed and when the base follows so that the pad stays put."""
        return self._reach

    @cached_property
    def _reach(self) -> float:
        amplitudes = np.linspace(0.0, 1.0, 4 * self._spec.closing_steps + 1)
        radius = 0.0
        for eigengrasp in range(len(self._spec.eigengrasps)):
            q = self.joint_positions(eigengrasp, amplitudes)
            poses = self.link_poses_batch(q)
            pads, _ = self.primary_contact(q)
            for centre in (pads, np.broadcast_to(pads[0], pads.shape)):
                for link in self.collision_links:
                    pose = poses[link]
                    local = np.einsum("sji,sj->si", pose[:, :3, :3], centre - pose[:, :3, 3])
                    for piece in self._shapes[link]:
                        radius = max(radius, float(piece.farthest(local).max()))
        return radius

    def lowest_z(self, base_pose: np.ndarray, q: np.ndarray) -> float:
        """The lowest world z (m) of any collision shape with the base at ``base_pose`` (4, 4, world)
        and joint positions q (J,): hull vertices, box corners, cylinder rims, sphere bottoms."""
        poses = self.link_poses(q)
        lowest = np.inf
        for link in self.collision_links:
            world = np.asarray(base_pose, dtype=float) @ poses[link]
            down = -world[2, :3][None]  # world −z in the link frame: rows of Rᵀ
            for piece in self._shapes[link]:
                lowest = min(lowest, world[2, 3] - float(piece.support(down)[0]))
        return float(lowest)
