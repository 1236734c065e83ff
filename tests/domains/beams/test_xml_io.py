"""Reading RAMP beam-set and assembly XML: the published files and bad input."""

from __future__ import annotations

import threading
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from joinery.domains.beams.model.assembly import FitKind
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset
from joinery.errors import InputError
from tests.conftest import DATA, PLANNABLE_RAMP, RAMP

THESIS_DOMAINS = ["d1", "d2", "d3", "d4"]


@pytest.fixture(scope="module")
def published(ramp: Path):
    return load_beamset(ramp / "example_beamset_latest.xml")


@pytest.fixture(scope="module")
def thesis(ramp: Path):
    return load_beamset(ramp / "thesis" / "beamset.xml")


@pytest.fixture(scope="module")
def shipped():
    return load_beamset(DATA / "ramp_beams.xml")


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _problems(load, *args, seconds: float = 2.0) -> InputError:
    """Run a loader in a thread so that a looping chain walk fails the test instead of hanging it."""
    outcome: dict[str, object] = {}

    def target() -> None:
        try:
            outcome["value"] = load(*args)
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            outcome["error"] = exc

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(seconds)
    assert not worker.is_alive(), f"{load.__name__} did not return within {seconds} s"
    error = outcome.get("error")
    assert isinstance(error, InputError), f"expected InputError, got {outcome}"
    return error


def _one_beam(body: str) -> str:
    return f'<?xml version="1.0"?>\n<data>\n<beam name="x">\n{body}\n</beam>\n</data>\n'


# -- the published files -------------------------------------------------------


def test_published_beamset_repairs_its_two_link_defects_with_warnings(published):
    assert len(published.warnings) == 2
    child, parent = sorted(published.warnings, key=lambda w: "b5j3" in w)
    assert "b2j1" in child and "child link names itself" in child and "b2l1" in child
    assert "b5j3" in parent and "parent link names a joint" in parent and "b5l2" in parent
    assert all(str(RAMP / "example_beamset_latest.xml") in w for w in published.warnings)


def test_published_beams_equal_the_corrected_thesis_beams(published, thesis):
    assert thesis.warnings == ()
    assert [b.name for b in published.beams] == [f"b{i}" for i in range(1, 10)]
    assert [(b.name, b.parts) for b in published.beams] == [(b.name, b.parts) for b in thesis.beams]


def test_joint_positions_of_b7_follow_the_part_offsets(thesis):
    # in-f-end 23.2, angle-f 33.0, thru-f 17.6; links 70 mm each
    j2 = 23.2 + 70 + 33.0
    j3 = j2 + 33.0 + 70 + 17.6
    j4 = j3 + 17.6 + 70 + 33.0
    j5 = j4 + 33.0 + 70 + 23.2
    positions = [j.position_mm for j in thesis.by_name["b7"].joints]
    assert positions == pytest.approx([0.0, 126.2, 246.8, 367.4, 493.6], abs=1e-9)
    assert positions == pytest.approx([0.0, j2, j3, j4, j5], abs=1e-9)
    assert thesis.by_name["b7"].span_mm == pytest.approx(493.6)


def test_hard_1_reuses_b9j3_and_has_a_two_female_connection(ramp, thesis):
    error = _problems(load_assembly, ramp / "assembly_hard_1.xml", thesis)
    assert error.path == str(ramp / "assembly_hard_1.xml")
    reuse = [p for p in error.problems if "used in two connections" in p]
    assert len(reuse) == 1 and "b9j3" in reuse[0] and "C12" in reuse[0] and "C15" in reuse[0]
    female = [p for p in error.problems if "two female sides" in p]
    assert len(female) == 1 and "C12" in female[0] and "b9j3" in female[0] and "b5j2" in female[0]


def test_hard_3_reuses_b6j2(ramp, thesis):
    error = _problems(load_assembly, ramp / "assembly_hard_3.xml", thesis)
    assert len(error.problems) == 1
    problem = error.problems[0]
    assert "b6j2" in problem and "C1" in problem and "C3" in problem
    assert problem.startswith("line ")


ASSEMBLY_FILES = [RAMP / f"{name}.xml" for name in PLANNABLE_RAMP] + \
                 [RAMP / "thesis" / f"{d}.xml" for d in THESIS_DOMAINS] + \
                 [DATA / f"{d}.xml" for d in THESIS_DOMAINS]


@pytest.mark.parametrize("beamset_name", ["published", "thesis", "shipped"])
@pytest.mark.parametrize("path", ASSEMBLY_FILES, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_plannable_assembly_loads_with_every_beam_set(ramp, path, beamset_name, request):
    beamset = request.getfixturevalue(beamset_name)
    assembly = load_assembly(path, beamset)
    root = ET.parse(path).getroot()
    assert set(assembly.components) == {c.get("beam") for c in root.iter("component")}
    assert [c.name for c in assembly.connections] == [c.get("name") for c in root.iter("connection")]
    base = [c.get("beam") for c in root.iter("component") if c.get("base") == "True"]
    assert assembly.components[0] == assembly.base == base[0]
    assert len(set(assembly.pegs)) == len(assembly.connections)


@pytest.mark.parametrize(("domain", "beams", "pegs"), [("d1", 4, 4), ("d2", 5, 6), ("d3", 6, 8), ("d4", 7, 10)])
def test_thesis_domains_have_the_published_sizes(ramp, shipped, domain, beams, pegs):
    for path in (ramp / "thesis" / f"{domain}.xml", DATA / f"{domain}.xml"):
        assembly = load_assembly(path, shipped)
        assert (len(assembly.components), len(assembly.pegs)) == (beams, pegs)


def test_connection_kinds_and_sides(ramp, thesis):
    medium = {c.name: c for c in load_assembly(ramp / "assembly_medium_1.xml", thesis).connections}
    c4 = medium["C4"]
    assert (c4.kind, c4.male_beam, c4.male_joint, c4.female_beam, c4.female_joint) == \
        (FitKind.THROUGH, "b1", "b1j2", "b9", "b9j3")
    # the file lists the female side first: the loader puts the male side first
    c2 = medium["C2"]
    assert (c2.kind, c2.male_beam, c2.male_joint, c2.female_beam, c2.female_joint) == \
        (FitKind.INTO, "b9", "b9j1", "b4", "b4j2")
    assert c2.peg == "peg_c2"
    hard = {c.name: c for c in load_assembly(ramp / "assembly_hard_2.xml", thesis).connections}
    c6 = hard["C6"]
    assert (c6.kind, c6.male_beam, c6.male_joint, c6.female_beam, c6.female_joint) == \
        (FitKind.THROUGH, "b6", "b6j2", "b9", "b9j3")
    assert all(c.kind is FitKind.INTO for name, c in hard.items() if name != "C6")


# -- bad beam sets -------------------------------------------------------------


def test_unreadable_file_names_the_path(tmp_path):
    error = _problems(load_beamset, tmp_path / "absent.xml")
    assert error.path == str(tmp_path / "absent.xml")
    assert "cannot read file" in error.problems[0]


def test_malformed_xml_reports_the_line(tmp_path):
    path = _write(tmp_path, "bad.xml", '<data>\n<beam name="x">\n<joint name="x1" part="in-m-end">\n</beam>\n</data>\n')
    error = _problems(load_beamset, path)
    assert str(path) in str(error)
    assert len(error.problems) == 1 and error.problems[0].startswith("line 4,")
    assert "malformed XML" in error.problems[0]


def test_wrong_root_element(tmp_path):
    path = _write(tmp_path, "root.xml", "<assembly/>\n")
    error = _problems(load_beamset, path)
    assert "line 1" in error.problems[0] and "<assembly>" in error.problems[0] and "<data>" in error.problems[0]


def test_unknown_part_type_names_joint_line_and_value(tmp_path):
    path = _write(tmp_path, "part.xml", _one_beam(
        '<joint name="x1" part="in-q"><child link="xl1"/></joint>\n'
        '<link name="xl1" length="10"><parent joint="x1"/><child joint="x2"/></link>\n'
        '<joint name="x2" part="in-m-end"><parent link="xl1"/></joint>'))
    error = _problems(load_beamset, path)
    assert str(path) in str(error)
    assert len(error.problems) == 1
    assert "line 4" in error.problems[0] and "<joint x1>" in error.problems[0] and "'in-q'" in error.problems[0]


@pytest.mark.parametrize(("length", "what"), [("-5", "is out of range"), ("0", "is out of range"),
                                             ("abc", "is not a number")])
def test_link_length_must_be_a_positive_number(tmp_path, length, what):
    body = ('<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
            f'<link name="xl1" length="{length}"><parent joint="x1"/><child joint="x2"/></link>\n'
            '<joint name="x2" part="in-m-end"><parent link="xl1"/></joint>')
    error = _problems(load_beamset, _write(tmp_path, "len.xml", _one_beam(body)))
    assert error.problems == [f"line 5: <link xl1>: length={length!r} {what}: a link is 1 to 1000 mm long (the "
                              "Panda reaches 855 mm: no longer part fits its cell; the RAMP kit's links are 70 to "
                              "163.32 mm)"]


@pytest.mark.parametrize("length", ["nan", "inf"])
def test_link_length_must_be_finite(tmp_path, length):
    body = ('<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
            f'<link name="xl1" length="{length}"><parent joint="x1"/><child joint="x2"/></link>\n'
            '<joint name="x2" part="in-m-end"><parent link="xl1"/></joint>')
    path = _write(tmp_path, "len.xml", _one_beam(body))
    with pytest.raises(InputError, match="xl1"):
        load_beamset(path)


def test_link_referencing_a_missing_joint(tmp_path):
    body = ('<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
            '<link name="xl1" length="10"><parent joint="x1"/><child joint="x9"/></link>')
    error = _problems(load_beamset, _write(tmp_path, "missing.xml", _one_beam(body)))
    assert error.problems == ["line 5: <link xl1>: child joint x9 is a missing joint"]


LOOPS = {
    "joint names itself as its child link": '<joint name="x1" part="in-m-end"><child link="x1"/></joint>',
    "link whose child is its own parent joint": (
        '<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
        '<link name="xl1" length="10"><parent joint="x1"/><child joint="x1"/></link>'),
    "link names itself as its child joint": (
        '<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
        '<link name="xl1" length="10"><parent joint="x1"/><child joint="xl1"/></link>'),
    "two joints in a ring": (
        '<joint name="x1" part="in-f"><child link="xl1"/><parent link="xl2"/></joint>\n'
        '<link name="xl1" length="10"><parent joint="x1"/><child joint="x2"/></link>\n'
        '<joint name="x2" part="in-f"><parent link="xl1"/><child link="xl2"/></joint>\n'
        '<link name="xl2" length="10"><parent joint="x2"/><child joint="x1"/></link>'),
    "tail that loops back": (
        '<joint name="x1" part="in-m-end"><child link="xl1"/></joint>\n'
        '<link name="xl1" length="10"><parent joint="x1"/><child joint="x2"/></link>\n'
        '<joint name="x2" part="in-f"><parent link="xl1"/><child link="xl2"/></joint>\n'
        '<link name="xl2" length="10"><parent joint="x2"/><child joint="x3"/></link>\n'
        '<joint name="x3" part="in-f"><parent link="xl2"/><child link="xl3"/></joint>\n'
        '<link name="xl3" length="10"><parent joint="x3"/><child joint="x2"/></link>'),
}


@pytest.mark.parametrize("body", LOOPS.values(), ids=LOOPS.keys())
def test_a_looping_chain_is_an_error_not_a_hang(tmp_path, body):
    path = _write(tmp_path, "loop.xml", _one_beam(body))
    error = _problems(load_beamset, path)
    assert error.path == str(path) and str(path) in str(error)
    assert error.problems
    assert all("x1" in p or "xl1" in p or "<beam x>" in p for p in error.problems)


@pytest.mark.parametrize("case", ["two joints in a ring", "tail that loops back"])
def test_chain_loop_problems_name_the_beam_line(tmp_path, case):
    error = _problems(load_beamset, _write(tmp_path, "loop.xml", _one_beam(LOOPS[case])))
    assert all(p.startswith("line ") for p in error.problems)


# -- bad assemblies ------------------------------------------------------------

C1 = '<connection name="C1"><element component="b4" joint="b4j1"/><element component="b7" joint="b7j1"/></connection>'


def _assembly(tmp_path: Path, *lines: str) -> Path:
    return _write(tmp_path, "asm.xml", "\n".join(['<?xml version="1.0"?>', "<assembly>", *lines, "</assembly>", ""]))


def test_good_small_assembly_loads(tmp_path, shipped):
    path = _assembly(tmp_path, '<component beam="b4"/>', '<component beam="b7" base="true"/>', C1)
    assembly = load_assembly(path, shipped)
    assert assembly.components == ("b7", "b4") and assembly.movable == ("b4",)
    assert assembly.name == "asm" and assembly.path == str(path)


def test_malformed_assembly_reports_the_line(tmp_path, shipped):
    path = _assembly(tmp_path, '<component beam="b7" base="True">', C1)
    error = _problems(load_assembly, path, shipped)
    assert len(error.problems) == 1 and error.problems[0].startswith("line 5,")


CASES = {
    "beam missing from the beam set": (
        ['<component beam="b7" base="True"/>', '<component beam="b4"/>', '<component beam="b99"/>', C1],
        ["line 5", "<component b99>", "b99 is not in beam set"]),
    "connection naming a missing joint": (
        ['<component beam="b7" base="True"/>', '<component beam="b4"/>',
         '<connection name="C1"><element component="b4" joint="b4j9"/>'
         '<element component="b7" joint="b7j1"/></connection>'],
        ["line 5", "C1", "has no joint b4j9"]),
    "no base": (
        ['<component beam="b7"/>', '<component beam="b4"/>', C1],
        ["no component is marked base"]),
    "two bases": (
        ['<component beam="b7" base="True"/>', '<component beam="b4" base="True"/>', C1],
        ["two or more bases", "b7", "b4"]),
    "two male sides": (
        ['<component beam="b7" base="True"/>', '<component beam="b4"/>', '<component beam="b5"/>', C1,
         '<connection name="C2"><element component="b4" joint="b4j3"/>'
         '<element component="b5" joint="b5j1"/></connection>'],
        ["line 7", "<connection C2>", "two male sides", "b4j3", "b5j1"]),
    "beam not connected to the base": (
        ['<component beam="b7" base="True"/>', '<component beam="b4"/>', '<component beam="b5"/>', C1],
        ["not connected to the base b7", "b5"]),
    "duplicate connection names": (
        ['<component beam="b7" base="True"/>', '<component beam="b4"/>', '<component beam="b5"/>', C1,
         '<connection name="c1"><element component="b5" joint="b5j1"/>'
         '<element component="b7" joint="b7j5"/></connection>'],
        ["line 7", "connection name c1 is used twice"]),
}


@pytest.mark.parametrize(("lines", "expected"), CASES.values(), ids=CASES.keys())
def test_bad_assembly_names_file_element_and_line(tmp_path, shipped, lines, expected):
    path = _assembly(tmp_path, *lines)
    error = _problems(load_assembly, path, shipped)
    assert error.path == str(path) and str(error).startswith(f"{path}: 1 problem(s)")
    assert len(error.problems) == 1
    for text in expected:
        assert text in error.problems[0]


def test_every_problem_of_an_assembly_is_reported_together(tmp_path, shipped):
    path = _assembly(tmp_path, '<component beam="b7"/>', '<component beam="b99"/>', '<component beam="b4"/>',
                     '<connection name="C1"><element component="b4" joint="b4j9"/>'
                     '<element component="b7" joint="b7j1"/></connection>')
    error = _problems(load_assembly, path, shipped)
    assert len(error.problems) == 3
    assert any("b99" in p for p in error.problems)
    assert any("b4j9" in p for p in error.problems)
    assert any("no component is marked base" in p for p in error.problems)
