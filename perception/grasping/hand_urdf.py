"""The URDF to load for a hand: its own file, or a hand-only copy of a bigger URDF.

A hand that keeps only some links of a bigger URDF (the Panda hand of pybullet_data's arm)
gets a URDF with those links, the joints between them and absolute mesh paths, written to
the cache (:mod:`.cache`) under a hash of its text.
"""

from __future__ import annotations

import hashlib
import xml.etree.ElementTree as ET
from pathlib import Path

from joinery.cache import cache_dir, write_atomic
from joinery.errors import PerceptionError

from .hand_spec import HandSpec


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
        elif element.tag == "joint" and _joint_links(spec, element) <= keep:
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
        write_atomic(path, text)
    return path


def _joint_links(spec: HandSpec, joint: ET.Element) -> set[str | None]:
    """The parent and child link of a URDF ``<joint>``; PerceptionError when it lacks either."""
    parent, child = joint.find("parent"), joint.find("child")
    if parent is None or child is None:
        raise PerceptionError(f"{spec.urdf}: <joint name={joint.get('name')!r}> needs a <parent> and a <child>")
    return {parent.get("link"), child.get("link")}
