"""Bad RAMP input through ``joinery plan``: exit 2, the file, element and line named, no traceback.

One test per class of bad input (numbers, booleans, names, the format's shape, encodings,
the ``--pddl`` directory), each over a few examples made from the shipped files.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from joinery.domains.beams.model.xml_io import MAX_COMPONENTS, load_assembly, load_beamset
from joinery.errors import InputError
from joinery.executive.cli import main
from tests.conftest import DATA

BEAMS = (DATA / "ramp_beams.xml").read_text()
D1 = (DATA / "d1.xml").read_text()


def plan(capsys, assembly: Path, beams: Path, *options: str) -> tuple[int, str, str]:
    """``joinery plan`` in-process: exit code, stdout, stderr; never a traceback."""
    try:
        code = main(["plan", str(assembly), "--beams", str(beams), "--json", *options])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    return code, captured.out, captured.err


def edited(tmp_path: Path, name: str, text: str, old: str, new: str) -> tuple[Path, int]:
    """``text`` with ``old`` replaced once by ``new``, written to ``name``; and the line it is on."""
    assert text.count(old) == 1, old
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path, text[:text.index(old)].count("\n") + 1


def refused(capsys, assembly: Path, beams: Path, *named: str) -> str:
    code, out, err = plan(capsys, assembly, beams)
    assert (code, out) == (2, ""), err
    assert err.startswith("error: ")
    for text in named:
        assert text in err
    return err


# -- numbers -------------------------------------------------------------------


@pytest.mark.parametrize("length", ["1e7", "1e300", "1000.5", "0", "-120", "0.5", "1e-300", "nan", "inf", "-inf",
                                    "abc", "", "12mm", "1_000", "0x10", "٣",
                                    pytest.param("9" * 5000, id="5000 digits")])
def test_link_lengths_outside_a_robot_cell_are_refused(capsys, tmp_path, length):
    beams, line = edited(tmp_path, "beams.xml", BEAMS, '<link name="b4l1" length="120">',
                         f'<link name="b4l1" length="{length}">')
    err = refused(capsys, DATA / "d1.xml", beams, str(beams), f"line {line}: <link b4l1>",
                  f"length={length[:40]!r}"[:-1], "a link is 1 to 1000 mm long", "the Panda reaches 855 mm")
    assert "is out of range" in err or "is not a number" in err


@pytest.mark.parametrize("length", ["1", "1000", "999.5", " 120 ", "1.2e2", "+120"])
def test_link_lengths_within_the_bounds_are_read(tmp_path, length):
    beams, _ = edited(tmp_path, "beams.xml", BEAMS, '<link name="b4l1" length="120">',
                      f'<link name="b4l1" length="{length}">')
    link = load_beamset(beams).by_name["b4"].links[0]
    assert link.length_mm == float(length)


@pytest.mark.parametrize("marker", ["-1", "65536", "1e3", "1.5", "", "abc", "²", "nan",
                                    pytest.param("9" * 5000, id="5000 digits")])
def test_markers_must_be_whole_numbers(capsys, tmp_path, marker):
    beams, line = edited(tmp_path, "beams.xml", BEAMS, '<joint name="b4j1" part="in-m-end-feet">',
                         f'<joint name="b4j1" part="in-m-end-feet" marker="{marker}">')
    refused(capsys, DATA / "d1.xml", beams, str(beams), f"line {line}: <joint b4j1>", f"marker={marker[:40]!r}"[:-1],
            "is not a whole number from 0 to 65535")


def test_the_published_markers_are_read(ramp):
    beamset = load_beamset(ramp / "example_beamset_latest.xml")
    assert beamset.by_name["b1"].joints[0].marker == 1
    assert beamset.by_name["b8"].joints[0].marker == beamset.by_name["b9"].joints[0].marker == 13


def test_too_many_components_are_refused(tmp_path):
    beams = tmp_path / "beams.xml"
    chain = ('<joint name="{b}j1" part="in-m-end"><child link="{b}l1"/></joint>'
             '<link name="{b}l1" length="100"><parent joint="{b}j1"/><child joint="{b}j2"/></link>'
             '<joint name="{b}j2" part="in-m-end"><parent link="{b}l1"/></joint>')
    names = [f"x{i}" for i in range(MAX_COMPONENTS + 1)]
    beams.write_text("<data>" + "".join(f'<beam name="{b}">{chain.format(b=b)}</beam>' for b in names) + "</data>")
    assembly = tmp_path / "asm.xml"
    assembly.write_text("<assembly>" + "".join(f'<component beam="{b}"/>' for b in names) + "</assembly>")
    expected = f"line 1: <component x{MAX_COMPONENTS}>: {MAX_COMPONENTS + 1} components: an assembly has at most"
    with pytest.raises(InputError, match=expected):
        load_assembly(assembly, load_beamset(beams))


# -- booleans ------------------------------------------------------------------


@pytest.mark.parametrize(("attribute", "value"), [("flipped", "maybe"), ("flipped", ""), ("flipped", "yes"),
                                                  ("flipped", "2"), ("base", "no"), ("base", "None")])
def test_booleans_accept_only_true_and_false(capsys, tmp_path, attribute, value):
    old = '<component beam="b8" flipped="True"/>'
    assembly, line = edited(tmp_path, "asm.xml", D1, old, f'<component beam="b8" {attribute}="{value}"/>')
    refused(capsys, assembly, DATA / "ramp_beams.xml", str(assembly), f"line {line}: <component b8>",
            f"{attribute}={value!r} is not a boolean")


@pytest.mark.parametrize(("value", "flipped"), [("True", True), ("TRUE", True), ("true", True), ("1", True),
                                                ("False", False), ("false", False), ("0", False)])
def test_boolean_spellings(tmp_path, value, flipped):
    assembly, _ = edited(tmp_path, "asm.xml", D1, 'flipped="True"', f'flipped="{value}"')
    loaded = load_assembly(assembly, load_beamset(DATA / "ramp_beams.xml"))
    assert ("b8" in loaded.flipped) is flipped


# -- names ---------------------------------------------------------------------


@pytest.mark.parametrize("name", ["rob0", "ROB0", "tgt_b5", "input_area", "peg_c1", "a b", "b\u03b2", "7"])
def test_names_the_planner_cannot_take_are_refused(capsys, tmp_path, name):
    """A beam renamed in both files: the robot's name, the planner's own names, or one already used."""
    beams = tmp_path / "beams.xml"
    beams.write_text(BEAMS.replace('"b4"', f'"{name}"'))
    assembly = tmp_path / "asm.xml"
    assembly.write_text(D1.replace('"b4"', f'"{name}"'))
    line = BEAMS[:BEAMS.index('<beam name="b4">')].count("\n") + 1
    refused(capsys, assembly, beams, str(beams), f"line {line}: <beam {name}>")


def test_a_joint_named_like_another_beam_is_refused(capsys, tmp_path):
    beams, _ = edited(tmp_path, "beams.xml", BEAMS, '<joint name="b4j1"', '<joint name="B7"')
    beams.write_text(beams.read_text().replace('joint="b4j1"', 'joint="B7"'))
    line = BEAMS[:BEAMS.index('<beam name="b7">')].count("\n") + 1
    refused(capsys, DATA / "d1.xml", beams, str(beams), f"line {line}: <beam b7>: beam name b7 is already used by "
            "joint B7 of beam b4")


@pytest.mark.parametrize("name", ["c 1", "c_1", ""])
def test_connection_names_are_checked(capsys, tmp_path, name):
    assembly, line = edited(tmp_path, "asm.xml", D1, '<connection name="C1">', f'<connection name="{name}">')
    refused(capsys, assembly, DATA / "ramp_beams.xml", str(assembly), f"line {line}: <connection")


# -- the format's shape --------------------------------------------------------

SHAPES = {
    "unknown attribute": ('<component beam="b8" flipped="True"/>', '<component beam="b8" fliped="True"/>',
                          "assembly", ["<component b8>", "unknown attribute fliped='True'"]),
    "unknown element in the assembly": ('<component beam="b4"/>', '<component beam="b4"/><compnent beam="b9"/>',
                                        "assembly", ["<compnent b9>", "unknown element <compnent> in <assembly>"]),
    "unknown element in a connection": ('<element component="b4" joint="b4j3"/>',
                                        '<elemnt component="b4" joint="b4j3"/>',
                                        "assembly", ["<elemnt>", "unknown element <elemnt> in <connection C3>"]),
    "text in an element": ('<component beam="b4"/>', '<component beam="b4">True</component>',
                           "assembly", ["<component b4>", "unexpected text 'True'"]),
    "two parent references": ('<joint name="b4j2" part="in-f"><parent link="b4l1"/>',
                              '<joint name="b4j2" part="in-f"><parent link="b4l1"/><parent link="b4l2"/>',
                              "beams", ["<joint b4j2>", "at most 1 <parent>, found 2"]),
    "unknown element in a link": ('<link name="b4l1" length="120">', '<link name="b4l1" length="120"><lenght/>',
                                  "beams", ["<lenght>", "unknown element <lenght> in <link b4l1>"]),
    "end part in the middle": ('<joint name="b4j2" part="in-f">', '<joint name="b4j2" part="in-m-end">',
                               "beams", ["<joint b4j2>", "end part in-m-end in the middle of the beam"]),
    "middle part at an end": ('<joint name="b4j1" part="in-m-end-feet">', '<joint name="b4j1" part="in-f">',
                              "beams", ["<joint b4j1>", "middle part in-f at an end of the beam"]),
}


@pytest.mark.parametrize(("old", "new", "which", "named"), SHAPES.values(), ids=SHAPES.keys())
def test_elements_and_attributes_outside_the_format_are_refused(capsys, tmp_path, old, new, which, named):
    if which == "assembly":
        assembly, line = edited(tmp_path, "asm.xml", D1, old, new)
        beams, path = DATA / "ramp_beams.xml", assembly
    else:
        beams, line = edited(tmp_path, "beams.xml", BEAMS, old, new)
        assembly, path = DATA / "d1.xml", beams
    refused(capsys, assembly, beams, str(path), f"line {line}: ", *named)


def test_a_beam_of_one_joint_is_refused(capsys, tmp_path):
    beams = tmp_path / "beams.xml"
    beams.write_text(BEAMS.replace("</data>", '<beam name="b10"><joint name="b10j1" part="in-m-end"/></beam></data>'))
    refused(capsys, DATA / "d1.xml", beams, str(beams), "<beam b10>", "beam has no links")


# -- encodings -----------------------------------------------------------------

ENCODINGS = {
    "unknown encoding": b'<?xml version="1.0" encoding="bogus-8"?><assembly/>',
    "not utf-8": '<?xml version="1.0"?><assembly><component beam="b\u00e9"/></assembly>'.encode("latin-1"),
    "truncated": D1.encode()[:200],
    "empty": b"",
    "nul byte": D1.encode().replace(b"<assembly>", b"<assembly>\x00"),
}


@pytest.mark.parametrize("content", ENCODINGS.values(), ids=ENCODINGS.keys())
def test_files_that_cannot_be_decoded_are_refused(capsys, tmp_path, content):
    assembly = tmp_path / "asm.xml"
    assembly.write_bytes(content)
    refused(capsys, assembly, DATA / "ramp_beams.xml", str(assembly), "line ")


def test_utf16_and_a_byte_order_mark_are_read(capsys, tmp_path):
    for name, content in (("utf16.xml", D1.encode("utf-16")), ("bom.xml", b"\xef\xbb\xbf" + D1.encode())):
        path = tmp_path / name
        path.write_bytes(content)
        assert plan(capsys, path, DATA / "ramp_beams.xml")[0] == 0


# -- the --pddl directory ------------------------------------------------------


def test_pddl_naming_a_file_is_bad_input(capsys, tmp_path, data):
    existing = tmp_path / "file.txt"
    existing.write_text("keep me\n")
    for target, what in ((existing, "exists and is not a directory"), (existing / "sub", "cannot be created")):
        code, out, err = plan(capsys, data / "d1.xml", data / "ramp_beams.xml", "--pddl", str(target))
        assert (code, out) == (2, "")
        assert f"--pddl {target}: {what}" in err
    assert existing.read_text() == "keep me\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_pddl_in_a_read_only_directory_is_bad_input(capsys, tmp_path, data):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    code, _, err = plan(capsys, data / "d1.xml", data / "ramp_beams.xml", "--pddl", str(locked / "out"))
    assert code == 2 and "--pddl" in err and "no permission" in err


def test_pddl_that_cannot_be_made_is_bad_input(capsys, data):
    code, out, err = plan(capsys, data / "d1.xml", data / "ramp_beams.xml", "--pddl", "/proc/joinery-pddl")
    assert (code, out) == (2, "")
    assert "--pddl /proc/joinery-pddl: cannot" in err


def test_pddl_into_a_new_directory_still_works(capsys, tmp_path, data):
    code, out, err = plan(capsys, data / "d1.xml", data / "ramp_beams.xml", "--pddl", str(tmp_path / "a" / "b"))
    assert code == 0 and "wrote" in err
    assert sorted(p.name for p in (tmp_path / "a" / "b").iterdir()) == ["d1.pddl", "domain.pddl"]
