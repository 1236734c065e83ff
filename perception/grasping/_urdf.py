"""Reading a hand's URDF (thesis 4.6.4) with ``xml.etree``: the links of the hand, their
joints and their collision shapes, checked against the hand's spec.

Only the links of the hand are kept (``spec.links``, or every link below ``spec.base_link``),
rooted at the base link. Collision shapes are boxes, cylinders (along their z axis), spheres,
capsules and meshes (OBJ or STL, reduced to their convex hull), each stored in its link's
frame. Mesh files are found like pybullet does: ``package://a/b.obj`` and relative names
against the URDF's folder (then, for ``package://``, without the package name and beside the
folders above). A URDF is input, like the hand file naming it: what is wrong with it (or with a
mesh file it names) is a ``ConfigError`` naming the URDF and the element.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from joinery.errors import ConfigError, PerceptionError

from ._kinematics import MOVING, Joint
from ._meshfiles import mesh_vertices
from ._shapes import Shape, polytope
from .hand_spec import HandSpec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class HandTree:
    """A hand read from its URDF: links (base first, parents before children), joints (parents
    before children), each link's collision shapes and the actuated joints' limits (J, 2)."""

    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    shapes: dict[str, tuple[Shape, ...]]
    limits: np.ndarray


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()


class UrdfReader:
    """Reads one URDF: numbers, origins, geometry and mesh files, with errors naming the element."""

    def __init__(self, urdf: Path):
        self.urdf = urdf
        if not urdf.is_file():
            raise ConfigError(str(urdf), ["is not a file (a URDF)" if urdf.exists() else "URDF file not found"])
        try:
            self.root = ET.parse(urdf).getroot()
        except ET.ParseError as error:
            raise ConfigError(str(urdf), [f"cannot parse the URDF ({error})"]) from error
        except OSError as error:
            raise ConfigError(str(urdf), [f"cannot read the URDF: {error.strerror or error}"]) from error
        if self.root.tag != "robot":
            raise ConfigError(str(urdf), [f"the root element is <{self.root.tag}>, not <robot>"])

    def fail(self, where: str, what: str) -> ConfigError:
        return ConfigError(str(self.urdf), [f"{where}: {what}"])

    def positive(self, element: ET.Element, attribute: str, where: str, count: int = 1,
                 zero: bool = False) -> np.ndarray:
        """``count`` numbers of an attribute that must be positive (or, with ``zero``, at least 0)."""
        values = self.numbers(element, attribute, count, None, where)
        if np.any(values < 0) or (not zero and np.any(values == 0)):
            raise self.fail(where, f"{attribute}={element.get(attribute)!r}: expected "
                                   f"{'numbers of at least 0' if zero else 'positive numbers'}")
        return values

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
        pose[:3, :3] = rpy(*self.numbers(origin, "rpy", 3, [0, 0, 0], f"{where} <origin>"))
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

    def shape(self, collision: ET.Element, where: str) -> Shape:
        geometry = collision.find("geometry")
        if geometry is None or len(geometry) == 0:
            raise self.fail(where, "<collision> without a <geometry>")
        element = geometry[0]
        kind, where = element.tag, f"{where} <{element.tag}>"
        pose = self.origin(collision, where)
        rotation, shift = pose[:3, :3], pose[:3, 3]
        if kind == "box":
            half = self.positive(element, "size", where, 3) / 2
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            normals = np.concatenate([np.eye(3), -np.eye(3)])
            planes = np.concatenate([normals, -np.concatenate([half, half])[:, None]], axis=1)
            return polytope("box", corners, planes, rotation, shift)
        if kind in ("cylinder", "capsule"):
            radius = float(self.positive(element, "radius", where)[0])
            length = float(self.positive(element, "length", where, zero=kind == "capsule")[0])
            bound = np.hypot(radius, length / 2) if kind == "cylinder" else radius + length / 2
            return Shape(kind, shift, float(bound), axis=rotation[:, 2].copy(), radius=radius,
                          half_length=length / 2)
        if kind == "sphere":
            radius = float(self.positive(element, "radius", where)[0])
            return Shape("sphere", shift, radius, radius=radius)
        if kind == "mesh":
            filename = element.get("filename")
            if not filename:
                raise self.fail(where, "missing attribute 'filename'")
            scale = self.numbers(element, "scale", 3, [1, 1, 1], where)
            if np.any(scale == 0):
                raise self.fail(where, f"scale={element.get('scale')!r}: a zero scale flattens the mesh")
            try:
                vertices = mesh_vertices(self.mesh_file(filename, where)) * scale
            except ConfigError as error:
                raise self.fail(where, f"mesh {filename!r}: {'; '.join(error.problems)}") from error
            try:
                hull = ConvexHull(vertices)
            except (QhullError, ValueError) as error:
                raise self.fail(where, f"mesh {filename!r} has no convex hull with volume ({error})") from error
            planes = np.unique(np.round(hull.equations, 12), axis=0)
            return polytope("mesh", vertices[hull.vertices], planes, rotation, shift)
        raise self.fail(where, "unsupported collision geometry (box, cylinder, sphere, capsule or mesh)")


def read_hand(spec: HandSpec) -> HandTree:
    """Read the spec's URDF: keep the hand's links, check the spec against them.

    Raises ``ConfigError`` naming the URDF (and the element) for a URDF that is missing or
    unparsable, a base, touch, primary or kept link or a joint the URDF lacks, a touch link
    without collision geometry, an unsupported geometry or joint type, a size, radius or
    length that is not positive, joint limits the wrong way round, a missing or unreadable
    mesh; ``PerceptionError`` for a spec without touch links or eigengrasps.
    """
    reader = UrdfReader(spec.urdf)
    root, urdf = reader.root, spec.urdf
    if not spec.touch_links:
        raise PerceptionError(f"hand {spec.name!r}: no touch links (a hand needs touch links and eigengrasps)")
    if not spec.eigengrasps:
        raise PerceptionError(f"hand {spec.name!r}: no eigengrasps (a hand needs touch links and eigengrasps)")
    elements = {e.get("name", ""): e for e in root.findall("link")}
    joint_elements = {e.get("name", ""): e for e in root.findall("joint")}
    children: dict[str, list[tuple[str, ET.Element]]] = {}   # parent link: (child link, joint) for each joint
    for element in joint_elements.values():
        parent_element, child_element = element.find("parent"), element.find("child")
        if parent_element is None or child_element is None or not parent_element.get("link") \
                or not child_element.get("link"):
            raise reader.fail(f"<joint name={element.get('name')!r}>", "needs a <parent link=...> and a "
                                                                     "<child link=...>")
        children.setdefault(parent_element.get("link", ""), []).append((child_element.get("link", ""), element))
    named = {"base_link": [spec.base_link], "primary_link": [spec.primary_link],
             "touch link": list(spec.touch_links), "kept link": list(spec.links)}
    for role, names in named.items():
        for name in names:
            if name not in elements:
                raise ConfigError(str(urdf), [f"{role} {name!r} of hand {spec.name!r} is not a link of the "
                                              f"URDF (links: {', '.join(sorted(elements))})"])
    for name in spec.joints:
        if name not in joint_elements:
            raise ConfigError(str(urdf), [f"joint {name!r} of hand {spec.name!r} is not a joint of the URDF "
                                          f"(joints: {', '.join(sorted(joint_elements))})"])
    kept = set(spec.links) | {spec.base_link} if spec.links else None
    links, joints, order = [spec.base_link], [], [spec.base_link]
    while order:  # breadth first from the base link: parents before children
        parent = order.pop(0)
        for child, element in children.get(parent, []):
            if kept is not None and child not in kept:
                continue
            if child in links:
                raise reader.fail(f"<joint name={element.get('name')!r}>",
                                  f"link {child!r} is reached twice (the links must form a tree)")
            joints.append(_joint(reader, element, parent, child, spec))
            links.append(child)
            order.append(child)
    missing = [name for name in (*spec.links, *spec.touch_links) if name not in links]
    if missing:
        raise ConfigError(str(urdf), [f"link(s) {', '.join(missing)} of hand {spec.name!r} do not hang below "
                                      f"base_link {spec.base_link!r} through the kept links"])
    moved = {joint.name for joint in joints}
    for name in spec.joints:
        if name not in moved:
            raise ConfigError(str(urdf), [f"joint {name!r} of hand {spec.name!r} moves no link below "
                                          f"{spec.base_link!r}"])
    shapes = {}
    for name in links:
        collisions = elements[name].findall("collision")
        shapes[name] = tuple(reader.shape(c, f"<link name={name!r}> <collision> {i}")
                             for i, c in enumerate(collisions))
    for name in spec.touch_links:
        if not shapes[name]:
            raise ConfigError(str(urdf), [f"touch link {name!r} of hand {spec.name!r} has no collision geometry"])
    by_index = {joint.index: joint for joint in joints if joint.index is not None}
    limits = np.array([by_index[i].limits for i in range(len(spec.joints))], dtype=float).reshape(-1, 2)
    return HandTree(tuple(links), tuple(joints), shapes, limits)


def _joint(reader: UrdfReader, element: ET.Element, parent: str, child: str, spec: HandSpec) -> Joint:
    """The joint ``element`` between links ``parent`` and ``child``."""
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
        if lower > upper:
            raise reader.fail(f"{where} <limit>", f"lower {lower:g} is above upper {upper:g}")
        limits = (float(lower), float(upper))
    return Joint(name, kind, parent, child, reader.origin(element, where), axis, limits, index)
