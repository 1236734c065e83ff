"""Read RAMP beam-set and assembly XML (thesis Fig. 6) into the frozen model.

Every problem in a file is collected and reported together, each naming the element
(with its line) and what is wrong. Chain defects that the links' own parent/child
references resolve are repaired with a warning.
"""

from __future__ import annotations

import logging
import math
import xml.etree.ElementTree as ET
import xml.parsers.expat as expat
from collections import deque
from dataclasses import dataclass
from pathlib import Path

from joinery.errors import InputError

from .model import Assembly, Beam, BeamSet, Connection, FitKind, layout_chain
from .parts import PartType, Sex

log = logging.getLogger(__name__)

_TRUE = {"true", "1", "yes"}


@dataclass(frozen=True)
class _Node:
    """One XML element with the line it starts on."""

    element: ET.Element
    line: int

    def where(self) -> str:
        name = self.element.get("name") or self.element.get("beam") or ""
        label = f"<{self.element.tag} {name}>" if name else f"<{self.element.tag}>"
        return f"line {self.line}: {label}"


def _parse(path: Path, root_tag: str) -> tuple[ET.Element, dict[int, int]]:
    """Parse with expat so that every element's start line is known."""
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise InputError(str(path), [f"cannot read file: {exc.strerror}"]) from exc
    builder = ET.TreeBuilder()
    parser = expat.ParserCreate()
    lines: dict[int, int] = {}

    def start(tag: str, attrs: dict[str, str]) -> None:
        lines[id(builder.start(tag, attrs))] = parser.CurrentLineNumber

    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        where = f"line {exc.lineno}, column {exc.offset}"
        raise InputError(str(path), [f"{where}: malformed XML ({expat.ErrorString(exc.code)})"]) from exc
    root = builder.close()
    if root.tag != root_tag:
        raise InputError(str(path), [f"line {lines[id(root)]}: root element is <{root.tag}>, expected <{root_tag}>"])
    return root, lines


def _ref(element: ET.Element, tag: str, attribute: str) -> str | None:
    child = element.find(tag)
    return None if child is None else child.get(attribute)


def load_beamset(path: str | Path) -> BeamSet:
    """Load a beam-set file; raise ``InputError`` listing every problem in it."""
    path = Path(path)
    root, lines = _parse(path, "data")
    problems: list[str] = []
    warnings: list[str] = []
    beams: list[Beam] = []
    seen_parts: dict[str, str] = {}
    for element in root.findall("beam"):
        node = _Node(element, lines[id(element)])
        name = element.get("name")
        if not name:
            problems.append(f"{node.where()}: beam has no name")
            continue
        if any(b.name == name for b in beams):
            problems.append(f"{node.where()}: beam {name} is defined twice")
            continue
        beam = _load_beam(path, name, element, lines, problems, warnings, seen_parts)
        if beam is not None:
            beams.append(beam)
    if not beams and not problems:
        problems.append("the file defines no <beam>")
    if problems:
        raise InputError(str(path), problems)
    log.info("loaded beam set %s: %d beams", path, len(beams))
    return BeamSet(str(path), tuple(beams), tuple(warnings))


def _load_beam(path: Path, name: str, element: ET.Element, lines: dict[int, int],
               problems: list[str], warnings: list[str], seen_parts: dict[str, str]) -> Beam | None:
    joints: dict[str, _Node] = {}
    links: dict[str, _Node] = {}
    before = len(problems)
    for child in element:
        node = _Node(child, lines[id(child)])
        part_name = child.get("name")
        if child.tag not in ("joint", "link"):
            problems.append(f"{node.where()}: unknown element <{child.tag}> in beam {name}")
            continue
        if not part_name:
            problems.append(f"{node.where()}: {child.tag} of beam {name} has no name")
            continue
        if part_name in seen_parts:
            problems.append(f"{node.where()}: part name {part_name} already used in beam {seen_parts[part_name]}")
            continue
        seen_parts[part_name] = name
        (joints if child.tag == "joint" else links)[part_name] = node
    types: dict[str, PartType] = {}
    for jname, node in joints.items():
        part = node.element.get("part")
        try:
            types[jname] = PartType(part)
        except ValueError:
            known = ", ".join(p.value for p in PartType)
            problems.append(f"{node.where()}: unknown part type {part!r} (known: {known})")
    lengths: dict[str, float] = {}
    for lname, node in links.items():
        raw = node.element.get("length")
        try:
            if raw is None:
                raise ValueError
            lengths[lname] = float(raw)
            if not math.isfinite(lengths[lname]) or lengths[lname] <= 0:
                raise ValueError
        except ValueError:
            problems.append(f"{node.where()}: link length {raw!r} is not a positive number of mm")
    if not joints:
        problems.append(f"line {lines[id(element)]}: <beam {name}>: beam has no joints")
    chain = _walk_chain(path, _Node(element, lines[id(element)]), joints, links, problems, warnings)
    if chain is None or len(problems) > before:
        return None
    spec: list[tuple[str, PartType | float, int | None]] = []
    for part_name in chain:
        if part_name in joints:
            marker = joints[part_name].element.get("marker")
            spec.append((part_name, types[part_name], int(marker) if marker and marker.isdigit() else None))
        else:
            spec.append((part_name, lengths[part_name], None))
    return layout_chain(name, spec)


def _walk_chain(path: Path, beam_node: _Node, joints: dict[str, _Node], links: dict[str, _Node],
                problems: list[str], warnings: list[str]) -> list[str] | None:
    """Order the parts joint, link, joint, ...; links' own references win over joints'."""
    beam = beam_node.where()
    link_ends: dict[str, tuple[str | None, str | None]] = {}
    for lname, node in links.items():
        parent = _ref(node.element, "parent", "joint")
        child = _ref(node.element, "child", "joint")
        for role, ref in (("parent", parent), ("child", child)):
            if ref is None:
                problems.append(f"{node.where()}: link has no {role} joint")
            elif ref not in joints:
                what = "itself" if ref == lname else ("a link" if ref in links else "a missing joint")
                problems.append(f"{node.where()}: {role} joint {ref} is {what}")
        link_ends[lname] = (parent, child)
    if any(p is None or c is None or p not in joints or c not in joints for p, c in link_ends.values()):
        return None
    after = {p: link for link, (p, _) in link_ends.items()}
    before = {c: link for link, (_, c) in link_ends.items()}
    for jname, node in joints.items():
        for role, table in (("parent", before), ("child", after)):
            ref = _ref(node.element, role, "link")
            if ref is None:
                continue
            expected = table.get(jname)
            if ref == expected:
                continue
            what = "itself" if ref == jname else ("a joint" if ref in joints else
                                                  ("link " + ref if ref in links else "missing link " + ref))
            if expected is not None:
                log.warning("%s: %s: %s link names %s; using %s from the links' own references",
                            path, node.where(), role, what, expected)
                warnings.append(f"{path}: {node.where()}: {role} link names {what}; "
                                f"used {expected} from the links' references")
            else:
                other = "child" if role == "parent" else "parent"
                problems.append(f"{node.where()}: {role} link names {what} and no link has this joint as its {other}")
    starts = [j for j in joints if j not in before]
    if len(starts) != 1:
        found = ", ".join(starts) or "none: the chain loops"
        problems.append(f"{beam}: broken chain: expected one first joint, found {len(starts)} ({found})")
        return None
    chain: list[str] = []
    joint: str | None = starts[0]
    seen: set[str] = set()
    while joint is not None:
        if joint in seen:
            problems.append(f"{beam}: self-referencing chain: joint {joint} is reached twice")
            return None
        seen.add(joint)
        chain.append(joint)
        link = after.get(joint)
        if link is None:
            break
        chain.append(link)
        joint = link_ends[link][1]
    missing = [n for n in list(joints) + list(links) if n not in chain]
    if missing:
        problems.append(f"{beam}: broken chain: {', '.join(missing)} not reachable from first joint {starts[0]}")
        return None
    return chain


def load_assembly(path: str | Path, beamset: BeamSet) -> Assembly:
    """Load an assembly against a beam set; raise ``InputError`` listing every problem."""
    path = Path(path)
    root, lines = _parse(path, "assembly")
    problems: list[str] = []
    components: list[str] = []
    component_lines: dict[str, int] = {}
    bases: list[str] = []
    flipped: set[str] = set()
    for element in root.findall("component"):
        node = _Node(element, lines[id(element)])
        beam = element.get("beam")
        if not beam:
            problems.append(f"{node.where()}: component has no beam attribute")
            continue
        if beam not in beamset.by_name:
            problems.append(f"{node.where()}: beam {beam} is not in beam set {beamset.path}")
            continue
        if beam in components:
            problems.append(f"{node.where()}: beam {beam} is listed twice")
            continue
        components.append(beam)
        component_lines[beam] = node.line
        if (element.get("base") or "").lower() in _TRUE:
            bases.append(beam)
        if (element.get("flipped") or "").lower() in _TRUE:
            flipped.add(beam)
    if not bases:
        problems.append("no component is marked base=\"True\"")
    elif len(bases) > 1:
        problems.append("two or more bases: " + ", ".join(f"{b} (line {component_lines[b]})" for b in bases))
    connections: list[Connection] = []
    joint_use: dict[str, str] = {}
    names: dict[str, str] = {}
    for element in root.findall("connection"):
        node = _Node(element, lines[id(element)])
        connection = _load_connection(node, beamset, components, lines, joint_use, names, problems)
        if connection is not None:
            connections.append(connection)
    base = bases[0] if bases else ""
    if not problems:
        unreached = _unconnected(base, components, connections)
        if unreached:
            problems.append(f"beams not connected to the base {base}: "
                            + ", ".join(f"{b} (line {component_lines[b]})" for b in unreached))
    if problems:
        raise InputError(str(path), problems)
    ordered = [base] + [c for c in components if c != base]
    log.info("loaded assembly %s: %d beams, %d connections", path, len(ordered), len(connections))
    return Assembly(path.stem, str(path), beamset, tuple(ordered), base, frozenset(flipped),
                    tuple(connections), beamset.warnings)


def _load_connection(node: _Node, beamset: BeamSet, components: list[str], lines: dict[int, int],
                     joint_use: dict[str, str], names: dict[str, str], problems: list[str]) -> Connection | None:
    name = node.element.get("name")
    if not name:
        problems.append(f"{node.where()}: connection has no name")
        return None
    if name.lower() in names:
        problems.append(f"{node.where()}: connection name {name} is used twice")
        return None
    names[name.lower()] = name
    elements = node.element.findall("element")
    if len(elements) != 2:
        problems.append(f"{node.where()}: a connection needs exactly two <element>s, found {len(elements)}")
        return None
    sides: list[tuple[str, str, PartType]] = []
    for element in elements:
        where = _Node(element, lines[id(element)]).where()
        beam, joint = element.get("component"), element.get("joint")
        if beam is None or beam not in components:
            problems.append(f"{where} in connection {name}: component {beam} is not a component of the assembly")
            continue
        try:
            if joint is None:
                raise KeyError(joint)
            part = beamset.by_name[beam].joint(joint).part
        except KeyError:
            problems.append(f"{where} in connection {name}: beam {beam} has no joint {joint}")
            continue
        if joint in joint_use:
            problems.append(f"{where}: joint {joint} is used in two connections: {joint_use[joint]} and {name}")
        else:
            joint_use[joint] = name
        sides.append((beam, joint, part))
    if len(sides) != 2:
        return None
    (b1, j1, p1), (b2, j2, p2) = sides
    if b1 == b2:
        problems.append(f"{node.where()}: connection {name} joins beam {b1} to itself")
        return None
    if p1.sex is p2.sex:
        problems.append(f"{node.where()}: connection {name} has two {p1.sex.value} sides: "
                        f"{j1} ({p1.value}) and {j2} ({p2.value})")
        return None
    if p1.sex is Sex.FEMALE:
        (b1, j1, p1), (b2, j2, p2) = (b2, j2, p2), (b1, j1, p1)
    kind = FitKind.THROUGH if p1.passes_through else FitKind.INTO
    return Connection(name, b1, j1, b2, j2, kind, f"peg_{name.lower()}")


def _unconnected(base: str, components: list[str], connections: list[Connection]) -> list[str]:
    reached = {base}
    queue = deque([base])
    while queue:
        beam = queue.popleft()
        for c in connections:
            if beam in c.beams:
                other = c.beam_of_other_side(beam)
                if other not in reached:
                    reached.add(other)
                    queue.append(other)
    return [c for c in components if c not in reached]
