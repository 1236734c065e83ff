"""Mutated RAMP files through ``joinery plan``: every one ends in 0, 1 or 2, never a traceback.

Each case takes one real pair of files (a RAMP assembly and its beam set, from
``../shared/ramp`` and ``domains/beams/data``), mutates one of the two with a fixed seed
(an element or attribute deleted, duplicated or retyped, a number swapped for text, huge
and tiny numbers, booleans spelled otherwise, names swapped, the file truncated or badly
encoded) and plans it in-process through ``joinery.executive.cli.main`` with a short time
limit (a mutated file may be plannable but slow). Measured on the 2-core CI machine:
300 cases in 8.5 s, 34 of them planned to the end, 266 refused as bad input
(the ``-s`` line the test prints gives the figures of each run).
"""

from __future__ import annotations

import copy
import json
import random
import re
import time
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest

from joinery.executive.cli import main
from tests.conftest import DATA, RAMP

SEED = 20240611
CASES = 300
TIME_LIMIT_S = "1"

PAIRS = [(RAMP / f"assembly_{name}.xml", RAMP / "example_beamset_latest.xml")
         for name in ("easy_1", "easy_3", "medium_1", "hard_1", "hard_2")]
PAIRS += [(RAMP / "thesis" / f"{name}.xml", RAMP / "thesis" / "beamset.xml") for name in ("d1", "d2")]
PAIRS += [(DATA / f"{name}.xml", DATA / "ramp_beams.xml") for name in ("d1", "d4", "easy_2", "medium_1")]

NUMBERS = ["abc", "", " ", "twelve", "12mm", "1,5", "0x10", "1e7", "1e300", "1e-300", "-120", "0", "-0", "nan",
           "inf", "-inf", "1e999", "99999999999999999999", "1_000", "  120  ", "120.", ".5", "²", "٣", "+7",
           "1000", "1000.001", "0.5", "9" * 5000]
BOOLEANS = ["maybe", "", "TRUE", "true", "False", "false", "0", "1", "yes", "None", "  True  ", "T"]
NAMES = ["", " ", "b1", "b7", "b4j1", "C1", "rob0", "peg_c1", "in_b4", "β1", "a b", "x" * 300, "1", "b7j1 ",
         "input_area", "B7"]
TAGS = ["beam", "joint", "link", "parent", "child", "component", "connection", "element", "data", "assembly",
        "Joint", "lnk", "x"]
ATTRIBUTES = ["name", "part", "marker", "length", "joint", "link", "beam", "base", "flipped", "component",
              "Name", "lenght", "flliped", "xmlns", "version"]


@dataclass(frozen=True)
class Case:
    """One mutated input: the files to plan and what was done to them."""

    assembly: Path
    beams: Path
    mutation: str


def _elements(root: ET.Element) -> list[tuple[ET.Element, ET.Element]]:
    """Every (parent, element) pair under the root."""
    return [(parent, child) for parent in root.iter() for child in parent]


def _attributes(root: ET.Element) -> list[tuple[ET.Element, str]]:
    return [(element, name) for element in root.iter() for name in element.attrib]


def _mutate_tree(rng: random.Random, root: ET.Element) -> str:
    """Change the tree in place; say what was done."""
    pairs = _elements(root)
    attributes = _attributes(root)
    kind = rng.choice(["delete element", "duplicate element", "retype element", "move element", "delete attribute",
                       "rename attribute", "add attribute", "number", "number", "boolean", "name", "swap values"])
    parent, element = rng.choice(pairs)
    if kind == "delete element":
        parent.remove(element)
    elif kind == "duplicate element":
        parent.insert(list(parent).index(element), copy.deepcopy(element))
    elif kind == "retype element":
        element.tag = rng.choice(TAGS)
    elif kind == "move element":
        parent.remove(element)
        rng.choice([root, *(e for _, e in _elements(root))]).append(element)
    elif kind == "add attribute":
        element.set(rng.choice(ATTRIBUTES), rng.choice(NUMBERS + BOOLEANS + NAMES))
    else:
        target, name = rng.choice(attributes)
        if kind == "delete attribute":
            del target.attrib[name]
        elif kind == "rename attribute":
            value = target.attrib.pop(name)
            target.set(rng.choice([a for a in ATTRIBUTES if a != name]), value)
        elif kind == "number":
            numeric = [(e, a) for e, a in attributes if a in ("length", "marker")] or attributes
            target, name = rng.choice(numeric)
            target.set(name, rng.choice(NUMBERS))
        elif kind == "boolean":
            flags = [(e, a) for e, a in attributes if a in ("base", "flipped")]
            if flags:
                target, name = rng.choice(flags)
            else:
                target, name = rng.choice(pairs)[1], rng.choice(["base", "flipped"])
            target.set(name, rng.choice(BOOLEANS))
        elif kind == "name":
            target.set(name, rng.choice(NAMES + [v for e, _ in attributes for v in e.attrib.values()]))
        else:  # swap the values of two attributes of the same name
            same = [(e, a) for e, a in attributes if a == name and e is not target]
            if same:
                other, _ = rng.choice(same)
                target.attrib[name], other.attrib[name] = other.attrib[name], target.attrib[name]
        return f"{kind} {name} on {_label(target)}"
    return f"{kind} {_label(element)}"


def _label(element: ET.Element) -> str:
    name = element.get("name") or element.get("beam") or element.get("joint") or element.get("link") or ""
    return f"<{element.tag} {name}>" if name else f"<{element.tag}>"


def _mutate_bytes(rng: random.Random, text: bytes) -> tuple[bytes, str]:
    kind = rng.choice(["truncate", "invalid utf-8", "utf-16", "bogus encoding", "latin-1 declared utf-8", "empty",
                       "bom", "nul byte", "doctype entity"])
    at = rng.randrange(len(text))
    if kind == "truncate":
        return text[:at], f"truncated at byte {at}"
    if kind == "invalid utf-8":
        return text[:at] + bytes([rng.randrange(0x80, 0x100)]) + text[at:], f"byte >= 0x80 at {at}"
    if kind == "utf-16":
        return text.decode("utf-8").encode("utf-16"), kind
    if kind == "bogus encoding":
        return text.replace(b'version="1.0"', b'version="1.0" encoding="bogus-8"', 1), kind
    if kind == "latin-1 declared utf-8":
        return text.replace(b'name="', 'name="\u00e9'.encode("latin-1"), 1), kind
    if kind == "empty":
        return b"", kind
    if kind == "bom":
        return b"\xef\xbb\xbf" + text, kind
    if kind == "nul byte":
        return text[:at] + b"\x00" + text[at:], f"NUL at {at}"
    body = text.split(b"?>", 1)[-1]
    return b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e "b7">]>' + body.replace(b'"b7"', b'"&e;"', 1), kind


def mutate(rng: random.Random, text: bytes) -> tuple[bytes, str]:
    """One to three mutations of an XML file's bytes."""
    if rng.random() < 0.2:
        return _mutate_bytes(rng, text)
    root = ET.fromstring(text)
    done = [_mutate_tree(rng, root) for _ in range(rng.choice([1, 1, 1, 2, 3]))]
    return b'<?xml version="1.0"?>\n' + ET.tostring(root), "; ".join(done)


def make_cases(directory: Path, seed: int = SEED, count: int = CASES) -> list[Case]:
    """``count`` mutated inputs written under ``directory``, the same for the same seed."""
    rng = random.Random(seed)
    cases = []
    for index in range(count):
        assembly, beams = rng.choice(PAIRS)
        if rng.random() < 0.1:  # the same beam or joint renamed in both files
            cases.append(_rename(rng, directory, index, assembly, beams))
            continue
        target = assembly if rng.random() < 0.6 else beams
        text, mutation = mutate(rng, target.read_bytes())
        path = directory / f"{index:03d}_{target.name}"
        path.write_bytes(text)
        if target is assembly:
            cases.append(Case(path, beams, f"{target.name}: {mutation}"))
        else:
            cases.append(Case(assembly, path, f"{target.name}: {mutation}"))
    return cases


def _rename(rng: random.Random, directory: Path, index: int, assembly: Path, beams: Path) -> Case:
    """Rename one beam or joint of the assembly in both files (a name the planner may not take)."""
    text = assembly.read_text()
    old = rng.choice(sorted(set(re.findall(r'(?:beam|component|joint)="([^"]+)"', text))))
    new = rng.choice(NAMES)
    paths = []
    for source in (assembly, beams):
        path = directory / f"{index:03d}_{source.name}"
        path.write_text(source.read_text().replace(f'"{old}"', f'"{new}"'))
        paths.append(path)
    return Case(paths[0], paths[1], f"{old} renamed {new!r} in both files")


def test_mutated_ramp_files_never_give_a_traceback(tmp_path, ramp, capsys):
    cases = make_cases(tmp_path)
    codes: Counter[int] = Counter()
    started = time.monotonic()
    for case in cases:
        argv = ["plan", str(case.assembly), "--beams", str(case.beams), "--time-limit", TIME_LIMIT_S, "--json"]
        try:
            code = main(argv)
        except (Exception, SystemExit) as exc:  # the test names the case
            pytest.fail(f"{case.mutation}: {type(exc).__name__} escaped main: {exc}\n  {' '.join(argv)}")
        captured = capsys.readouterr()
        output = captured.out + captured.err
        assert code in (0, 1, 2), f"{case.mutation}: exit {code}\n{output}"
        assert "Traceback" not in output, f"{case.mutation}:\n{output}"
        if code == 2:  # the message names the file
            assert captured.err.startswith("error: "), (case.mutation, captured.err)
            assert str(case.assembly) in captured.err or str(case.beams) in captured.err, (case.mutation, captured.err)
        else:  # a plan, or a status saying why there is none
            status = json.loads(captured.out)["status"]
            assert status in ({"solved"} if code == 0 else {"unsatisfiable", "timeout"}), (case.mutation, status)
        codes[code] += 1
    seconds = time.monotonic() - started
    with capsys.disabled():
        print(f"\nfuzz: {len(cases)} mutated RAMP files in {seconds:.1f} s, exit codes {dict(sorted(codes.items()))}")
    assert sum(codes.values()) == CASES
