"""Read RAMP beam-set and assembly XML (thesis Fig. 6) into the frozen model.

Every problem in a file is collected and reported together, each naming the element
(with its line) and what is wrong. Chain defects that the links' own parent/child
references resolve are repaired with a warning.

What is read is checked, not just parsed: only the elements and attributes of the format
(see ``_BEAMSET`` and ``_ASSEMBLY``), names that the planner can use (``NAME``, unique
across the beam set whatever their case), numbers that a robot cell can hold
(``LINK_MM``, ``MARKER_IDS``, ``MAX_COMPONENTS``) and booleans spelled ``true``/``false``
(any case) or ``1``/``0``.
"""

from __future__ import annotations

import logging
import math
import re
import xml.etree.ElementTree as ET
import xml.parsers.expat as expat
from collections import deque
from dataclasses import dataclass
from pathlib import Path

from joinery.domains.beams.model.assembly import ROBOT, Assembly, Beam, BeamSet, Connection, FitKind, layout_chain
from joinery.errors import InputError

from .parts import PartType, Sex

log = logging.getLogger(__name__)

LINK_MM = (1.0, 1000.0)
"""Shortest and longest link (mm). A link is one rigid piece of 20 mm extrusion that the Panda
carries by itself: the arm reaches 855 mm, so a link over a metre cannot be handled in its cell
(the RAMP kit's links are 70 to 163.32 mm); below 1 mm (the geometry's hole tolerance) it is no part."""
_LINK_RULE = (f"a link is {LINK_MM[0]:g} to {LINK_MM[1]:g} mm long (the Panda reaches 855 mm: no longer part fits "
              f"its cell; the RAMP kit's links are 70 to 163.32 mm)")
MARKER_IDS = (0, 65535)
"""Fiducial marker ids: whole numbers 0..65535 (every ArUco and AprilTag family fits)."""
MAX_COMPONENTS = 100
"""Most beams in one assembly: far more than a Panda cell presents (the largest study here is a
32-beam ladder), and it keeps the depth-first geometry search well within Python's recursion limit."""
NAME = re.compile(r"[A-Za-z][A-Za-z0-9-]*", re.ASCII)
"""Beam, joint, link and connection names: a letter, then letters, digits or '-'. The planner
derives its own names with '_' from them (``tgt_b4``, ``peg_c1``), so they cannot clash, and
every name is a valid ASP constant or string and PDDL object."""
_TRUE, _FALSE = {"true", "1"}, {"false", "0"}
"""Boolean spellings, compared case-insensitively (RAMP writes ``True``)."""
_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", re.ASCII)
_WHOLE = re.compile(r"\d+", re.ASCII)


@dataclass(frozen=True)
class _Node:
    """One XML element with the line it starts on."""

    element: ET.Element
    line: int

    def label(self) -> str:
        name = self.element.get("name") or self.element.get("beam") or ""
        name = _shorten(" ".join(name.split()))
        return f"<{self.element.tag} {name}>" if name else f"<{self.element.tag}>"

    def where(self) -> str:
        return f"line {self.line}: {self.label()}"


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
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        where = f"line {exc.lineno}, column {exc.offset}"
        raise InputError(str(path), [f"{where}: malformed XML ({expat.ErrorString(exc.code)})"]) from exc
    except (LookupError, ValueError) as exc:  # an encoding Python does not know, or bytes it cannot decode
        raise InputError(str(path), [f"line {parser.CurrentLineNumber}: cannot decode the file ({exc})"]) from exc
    root = builder.close()
    if root.tag != root_tag:
        raise InputError(str(path), [f"line {lines[id(root)]}: root element is <{root.tag}>, expected <{root_tag}>"])
    return root, lines


@dataclass(frozen=True)
class _Shape:
    """What an element may hold: its attributes, and each child tag with how often it may occur."""

    attributes: frozenset[str]
    children: dict[str, tuple[int, int]]


_NONE = _Shape(frozenset(), {})
_MANY = (0, 1 << 30)
_BEAMSET = {
    "data": _Shape(frozenset(), {"beam": _MANY}),
    "beam": _Shape(frozenset({"name"}), {"joint": _MANY, "link": _MANY}),
    "joint": _Shape(frozenset({"name", "part", "marker"}), {"parent": (0, 1), "child": (0, 1)}),
    "link": _Shape(frozenset({"name", "length"}), {"parent": (0, 1), "child": (0, 1)}),
    "joint/parent": _Shape(frozenset({"link"}), {}),
    "joint/child": _Shape(frozenset({"link"}), {}),
    "link/parent": _Shape(frozenset({"joint"}), {}),
    "link/child": _Shape(frozenset({"joint"}), {}),
}
"""The beam-set format: ``data`` holds beams, a beam its chain of joints and links."""
_ASSEMBLY = {
    "assembly": _Shape(frozenset(), {"component": _MANY, "connection": _MANY}),
    "component": _Shape(frozenset({"beam", "base", "flipped"}), {}),
    "connection": _Shape(frozenset({"name"}), {"element": _MANY}),
    "element": _Shape(frozenset({"component", "joint"}), {}),
}
"""The assembly format: components (beams) and connections of two elements (joints)."""


def _check_shape(root: ET.Element, lines: dict[int, int], shapes: dict[str, _Shape], problems: list[str]) -> None:
    """Report unknown attributes, unknown or repeated children and stray text, element by element.

    Shapes are looked up by ``parent/tag`` first, then by ``tag``; an unknown child is reported
    once and not looked into.
    """
    stack: list[tuple[ET.Element, _Shape]] = [(root, shapes[root.tag])]
    while stack:
        element, shape = stack.pop()
        node = _Node(element, lines[id(element)])
        for attribute in sorted(set(element.attrib) - shape.attributes):
            known = ", ".join(sorted(shape.attributes)) or "none"
            problems.append(f"{node.where()}: unknown attribute {attribute}={_shorten(element.attrib[attribute])!r} "
                            f"(<{element.tag}> takes: {known})")
        if element.text and element.text.strip():
            problems.append(f"{node.where()}: unexpected text {_shorten(element.text.strip())!r}")
        counts = {tag: 0 for tag in shape.children}
        for child in element:
            child_node = _Node(child, lines[id(child)])
            if child.tail and child.tail.strip():
                problems.append(f"{node.where()}: unexpected text {_shorten(child.tail.strip())!r} after <{child.tag}>")
            if child.tag not in shape.children:
                known = ", ".join(f"<{t}>" for t in shape.children) or "nothing"
                problems.append(f"{child_node.where()}: unknown element <{child.tag}> in {node.label()} "
                                f"(it holds {known})")
                continue
            counts[child.tag] += 1
            stack.append((child, shapes.get(f"{element.tag}/{child.tag}", shapes.get(child.tag, _NONE))))
        for tag, (least, most) in shape.children.items():
            if not least <= counts[tag] <= most:
                expected = f"exactly {least}" if least == most else (f"at most {most}" if least == 0 else
                                                                     f"at least {least}")
                problems.append(f"{node.where()}: {expected} <{tag}>, found {counts[tag]}")


def _by_line(problems: list[str]) -> list[str]:
    """Problems in file order (those that name no line last, as found)."""
    def line(problem: str) -> int:
        found = re.match(r"line (\d+)\b", problem)
        return int(found.group(1)) if found else 1 << 62
    return sorted(problems, key=line)


def _shorten(text: str, most: int = 40) -> str:
    """Text for a message: at most ``most`` characters."""
    return text if len(text) <= most else text[:most] + "..."


def _name_problem(what: str, name: str) -> str | None:
    """Why ``name`` cannot name a beam, joint, link or connection (None when it can)."""
    if NAME.fullmatch(name) is None:
        return (f"{what} name {_shorten(name)!r} is not a name: use a letter, then letters, digits or '-' "
                f"(no spaces or '_', which the planner's own names use)")
    if name.lower() == ROBOT:
        return f"{what} name {name!r} is the robot's name"
    return None


def _number(node: _Node, attribute: str, bounds: tuple[float, float], rule: str, problems: list[str]) -> float | None:
    """A decimal attribute within ``bounds``; None, with a problem ending in ``rule``, when it is
    missing, is not a plain decimal number (no nan, inf, hex or digit separators) or is out of range."""
    raw = node.element.get(attribute)
    low, high = bounds
    if raw is None:
        problems.append(f"{node.where()}: no {attribute}: {rule}")
        return None
    if _DECIMAL.fullmatch(raw.strip()) is None:
        problems.append(f"{node.where()}: {attribute}={_shorten(raw)!r} is not a number: {rule}")
        return None
    value = float(raw)
    if not (math.isfinite(value) and low <= value <= high):
        problems.append(f"{node.where()}: {attribute}={_shorten(raw)!r} is out of range: {rule}")
        return None
    return value


def _whole(node: _Node, attribute: str, bounds: tuple[int, int], problems: list[str]) -> int | None:
    """An optional whole-number attribute within ``bounds``."""
    raw = node.element.get(attribute)
    if raw is None:
        return None
    low, high = bounds
    digits = raw.strip()
    if _WHOLE.fullmatch(digits) is None or len(digits) > len(str(high)) or not low <= int(digits) <= high:
        problems.append(f"{node.where()}: {attribute}={_shorten(raw)!r} is not a whole number from {low} to {high}")
        return None
    return int(digits)


def _boolean(node: _Node, attribute: str, problems: list[str]) -> bool:
    """An optional boolean attribute: true/false in any case, or 1/0 (absent: false)."""
    raw = node.element.get(attribute)
    if raw is None:
        return False
    if raw.strip().lower() in _TRUE:
        return True
    if raw.strip().lower() not in _FALSE:
        problems.append(f"{node.where()}: {attribute}={_shorten(raw)!r} is not a boolean (write \"True\" or \"False\"; "
                        f"true/false in any case, or 1/0)")
    return False


def _ref(element: ET.Element, tag: str, attribute: str) -> str | None:
    child = element.find(tag)
    return None if child is None else child.get(attribute)


def load_beamset(path: str | Path) -> BeamSet:
    """Load a beam-set file; raise ``InputError`` listing every problem in it."""
    path = Path(path)
    root, lines = _parse(path, "data")
    problems: list[str] = []
    _check_shape(root, lines, _BEAMSET, problems)
    warnings: list[str] = []
    beams: list[Beam] = []
    names: dict[str, str] = {}  # every name in the set, lower-cased → what it names
    for element in root.findall("beam"):
        node = _Node(element, lines[id(element)])
        name = element.get("name")
        if not name:
            problems.append(f"{node.where()}: beam has no name")
            continue
        if any(b.name == name for b in beams):
            problems.append(f"{node.where()}: beam {name} is defined twice")
            continue
        bad_name = _name_problem("beam", name)
        if bad_name is not None:
            problems.append(f"{node.where()}: {bad_name}")
            continue
        if name.lower() in names:
            problems.append(f"{node.where()}: beam name {name} is already used by {names[name.lower()]}")
            continue
        names[name.lower()] = f"beam {name}"
        beam = _load_beam(path, name, element, lines, problems, warnings, names)
        if beam is not None:
            beams.append(beam)
    if not beams and not problems:
        problems.append("the file defines no <beam>")
    if problems:
        raise InputError(str(path), _by_line(problems))
    log.info("loaded beam set %s: %d beams", path, len(beams))
    return BeamSet(str(path), tuple(beams), tuple(warnings))


def _load_beam(path: Path, name: str, element: ET.Element, lines: dict[int, int],
               problems: list[str], warnings: list[str], names: dict[str, str]) -> Beam | None:
    joints: dict[str, _Node] = {}
    links: dict[str, _Node] = {}
    before = len(problems)
    for child in element:
        node = _Node(child, lines[id(child)])
        part_name = child.get("name")
        if child.tag not in ("joint", "link"):
            continue  # reported by _check_shape
        if not part_name:
            problems.append(f"{node.where()}: {child.tag} of beam {name} has no name")
            continue
        if part_name in joints or part_name in links:
            problems.append(f"{node.where()}: part name {part_name} is used twice in beam {name}")
            continue
        bad_name = _name_problem(child.tag, part_name)
        if bad_name is not None:
            problems.append(f"{node.where()}: {bad_name}")
        elif part_name.lower() in names:
            problems.append(f"{node.where()}: part name {part_name} already used by {names[part_name.lower()]}")
        else:
            names[part_name.lower()] = f"{child.tag} {part_name} of beam {name}"
        (joints if child.tag == "joint" else links)[part_name] = node  # still read, so that the chain is checked
    types: dict[str, PartType] = {}
    markers: dict[str, int | None] = {}
    for jname, node in joints.items():
        part = node.element.get("part")
        try:
            types[jname] = PartType(part)
        except ValueError:
            known = ", ".join(p.value for p in PartType)
            problems.append(f"{node.where()}: unknown part type {part!r} (known: {known})")
        markers[jname] = _whole(node, "marker", MARKER_IDS, problems)
    lengths: dict[str, float] = {}
    for lname, node in links.items():
        length = _number(node, "length", LINK_MM, _LINK_RULE, problems)
        if length is not None:
            lengths[lname] = length
    if not joints:
        problems.append(f"line {lines[id(element)]}: <beam {name}>: beam has no joints")
    elif not links:
        problems.append(f"line {lines[id(element)]}: <beam {name}>: beam has no links (a beam is joint, link, "
                        f"joint, ...: at least two joints and the link between them)")
    chain = _walk_chain(path, _Node(element, lines[id(element)]), joints, links, problems, warnings)
    if chain is None or len(problems) > before:
        return None
    _check_ends(chain, joints, types, problems)
    if len(problems) > before:
        return None
    spec: list[tuple[str, PartType | float, int | None]] = []
    for part_name in chain:
        if part_name in joints:
            spec.append((part_name, types[part_name], markers[part_name]))
        else:
            spec.append((part_name, lengths[part_name], None))
    return layout_chain(name, spec)


def _check_ends(chain: list[str], joints: dict[str, _Node], types: dict[str, PartType],
                problems: list[str]) -> None:
    """End part types only at a beam's two ends, middle part types only between them."""
    last = len(chain) - 1
    for index, part_name in enumerate(chain):
        if part_name not in joints:
            continue
        part, at_end = types[part_name], index in (0, last)
        if part.is_end and not at_end:
            problems.append(f"{joints[part_name].where()}: end part {part.value} in the middle of the beam "
                            f"(position {index // 2 + 1} of {last // 2 + 1} joints)")
        elif at_end and not part.is_end:
            problems.append(f"{joints[part_name].where()}: middle part {part.value} at an end of the beam "
                            f"(ends take in-m-end, in-m-end-feet, in-f-end or angle-m-end)")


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
    _check_shape(root, lines, _ASSEMBLY, problems)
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
        if _boolean(node, "base", problems):
            bases.append(beam)
        if _boolean(node, "flipped", problems):
            flipped.add(beam)
    if len(components) > MAX_COMPONENTS:
        first = components[MAX_COMPONENTS]
        problems.append(f"line {component_lines[first]}: <component {first}>: {len(components)} components: "
                        f"an assembly has at most {MAX_COMPONENTS} beams")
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
        raise InputError(str(path), _by_line(problems))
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
    bad_name = _name_problem("connection", name)
    if bad_name is not None:
        problems.append(f"{node.where()}: {bad_name}")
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
