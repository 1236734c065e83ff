"""Ladders of n rungs for scaling studies: two rails, n rungs, 2n pegs, as RAMP XML.

Rail ``ra`` is the base; every rung ends in male joints that go into one female
joint of each rail; rail ``rb`` (flipped, its sockets facing ``ra``) caps all rungs.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from .parts import PartType

PITCH_MM = 120.0
"""Distance between neighbouring rungs."""
RUNG_LINK_MM = 280.0


Chain = list[tuple[PartType | None, float | None]]
"""A beam's parts in order: a joint ``(its part type, None)`` or a link ``(None, its length in mm)``."""


def _beam(data: ET.Element, name: str, chain: Chain) -> None:
    beam = ET.SubElement(data, "beam", name=name)
    names = []
    joints = links = 0
    for part, _ in chain:
        if part is None:
            links += 1
            names.append(f"{name}l{links}")
        else:
            joints += 1
            names.append(f"{name}j{joints}")
    for i, (part, length) in enumerate(chain):
        attrs = {"name": names[i]}
        if part is None:
            attrs["length"] = f"{length:g}"
            element = ET.SubElement(beam, "link", attrs)
            ET.SubElement(element, "parent", joint=names[i - 1])
            ET.SubElement(element, "child", joint=names[i + 1])
        else:
            attrs["part"] = part.value
            element = ET.SubElement(beam, "joint", attrs)
            if i > 0:
                ET.SubElement(element, "parent", link=names[i - 1])
            if i < len(chain) - 1:
                ET.SubElement(element, "child", link=names[i + 1])


def _rail(rungs: int) -> Chain:
    end, middle = PartType.IN_F_END, PartType.IN_F
    chain: Chain = [(end, None)]
    left = end
    for k in range(1, rungs):
        right = end if k == rungs - 1 else middle
        chain += [(None, PITCH_MM - left.offset_mm - right.offset_mm), (right, None)]
        left = right
    return chain


def ladder_xml(rungs: int) -> tuple[str, str]:
    """Beam-set and assembly XML text of a ladder with ``rungs`` rungs (at least 2)."""
    if rungs < 2:
        raise ValueError("a ladder needs at least 2 rungs")
    data = ET.Element("data")
    _beam(data, "ra", _rail(rungs))
    _beam(data, "rb", _rail(rungs))
    for k in range(1, rungs + 1):
        _beam(data, f"r{k}", [(PartType.IN_M_END, None), (None, RUNG_LINK_MM), (PartType.IN_M_END, None)])
    assembly = ET.Element("assembly")
    ET.SubElement(assembly, "component", beam="ra", base="True")
    for k in range(1, rungs + 1):
        ET.SubElement(assembly, "component", beam=f"r{k}")
    ET.SubElement(assembly, "component", beam="rb", flipped="True")
    for k in range(1, rungs + 1):
        for side, rail, joint in (("a", "ra", 1), ("b", "rb", 2)):
            c = ET.SubElement(assembly, "connection", name=f"C{k}{side}")
            ET.SubElement(c, "element", component=f"r{k}", joint=f"r{k}j{joint}")
            ET.SubElement(c, "element", component=rail, joint=f"{rail}j{k}")
    for tree in (data, assembly):
        ET.indent(tree)
    header = '<?xml version="1.0"?>\n'
    return (header + ET.tostring(data, encoding="unicode") + "\n",
            header + ET.tostring(assembly, encoding="unicode") + "\n")


def write_ladder(rungs: int, directory: str | Path) -> tuple[Path, Path]:
    """Write ``ladder_<n>_beams.xml`` and ``ladder_<n>.xml``; return (assembly, beam set) paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    beams, assembly = ladder_xml(rungs)
    beam_path, assembly_path = directory / f"ladder_{rungs}_beams.xml", directory / f"ladder_{rungs}.xml"
    beam_path.write_text(beams)
    assembly_path.write_text(assembly)
    return assembly_path, beam_path
