"""Hand files: the shipped ones, and every problem of a bad one in one ConfigError naming the
file and the key (``joinery grasp --hand BAD.yaml`` exits 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from joinery.errors import ConfigError, PerceptionError
from joinery.executive import cli
from joinery.perception.grasping.hand_spec import HANDS, load_hand_spec

HAND = """name: stick
urdf: stick.urdf
base_link: base
joints: [slide, turn]
touch_links: [tip, base]
primary_link: tip
primary_contact: {point: [0, 0, 0.01], normal: [0, 0, 2]}
approach: [0, 3, 0]
open: [0, 0.5]
eigengrasps:
  - [0.1, 1]
"""


def _hand(tmp_path: Path, text: str = HAND) -> Path:
    (tmp_path / "stick.urdf").write_text("<robot name='stick'/>")
    path = tmp_path / "stick.yaml"
    path.write_text(text)
    return path


def _problems(path: Path) -> list[str]:
    with pytest.raises(ConfigError) as error:
        load_hand_spec(path)
    assert error.value.path == str(path)
    return error.value.problems


def test_a_hand_file_into_a_hand_spec(tmp_path):
    spec = load_hand_spec(_hand(tmp_path))
    assert spec.name == "stick" and spec.urdf == tmp_path / "stick.urdf"
    assert spec.joints == ("slide", "turn") and spec.touch_links == ("tip", "base") and spec.links == ()
    np.testing.assert_array_equal(spec.primary_normal, [0, 0, 1])  # normalised
    np.testing.assert_array_equal(spec.approach, [0, 1, 0])
    np.testing.assert_array_equal(spec.joint_positions(0, 0.5), [0.05, 1.0])
    assert (spec.closing_steps, spec.grip_force) == (40, 70.0)


def test_the_name_defaults_to_the_file_stem(tmp_path):
    assert load_hand_spec(_hand(tmp_path, HAND.replace("name: stick\n", ""))).name == "stick"


def test_shipped_hands_by_name():
    for path in sorted(HANDS.glob("*.yaml")):
        spec = load_hand_spec(path.stem)
        assert spec.urdf.is_file() and spec.primary_link in spec.touch_links
        assert all(e.shape == spec.open.shape == (len(spec.joints),) for e in spec.eigengrasps)
    with pytest.raises(PerceptionError, match="unknown hand 'robotiq'; known: panda, three_finger"):
        load_hand_spec("robotiq")


@pytest.mark.parametrize(("text", "problem"), [
    ("- urdf: stick.urdf\n", "the file: expected a mapping, found a list ([{'urdf': 'stick.urdf'}])"),
    ("stick\n", "the file: expected a mapping, found a string ('stick')"),
    (HAND + "grip_forse: 3\n", "unknown key grip_forse (did you mean grip_force?)"),
    (HAND.replace("[slide, turn]", "slide"), "key joints: expected a list, found a string ('slide')"),
    (HAND.replace("[tip, base]", "[]"), "key touch_links: expected a non-empty list, found an empty list"),
    (HAND.replace("{point: [0, 0, 0.01], normal", "{point: [0, 0], normal"),
     "key primary_contact.point: expected a list of 3 items, found 2 items ([0, 0])"),
    (HAND.replace("normal: [0, 0, 2]", "normal: [0, 0, 2], pint: [0, 0, 0]"),
     "unknown key primary_contact.pint (did you mean primary_contact.point?)"),
    (HAND + "closing_steps: 0\n", "key closing_steps: expected an integer greater than 0, found 0"),
    (HAND + "grip_force: '70 N'\n", "key grip_force: expected a number, found a string ('70 N')"),
    (HAND.replace("[0.1, 1]", "[0.1, true]"), "key eigengrasps[0][1]: expected a number, found a boolean (True)"),
    (HAND.replace("primary_link: tip", "primary_link: thumb"),
     "key primary_link: 'thumb' is not one of the touch links (tip, base)"),
    (HAND.replace("open: [0, 0.5]", "open: [0]"),
     "key open: expected one value for each of the 2 joints (slide, turn), found [0.0]"),
    (HAND.replace("[0.1, 1]", "[0, 0]"),
     "key eigengrasps[0]: expected a non-zero value for each of the 2 joints (slide, turn), found [0.0, 0.0]"),
    (HAND.replace("approach: [0, 3, 0]", "approach: [0, 0, 0]"),
     "key approach: expected a non-zero vector, found [0.0, 0.0, 0.0]"),
    (HAND.replace("urdf: stick.urdf", "urdf: ''"), "key urdf: expected a non-empty string, found ''"),
    (HAND.replace("primary_link: tip\n", "primary_link: tip\nprimary_link: base\n"),
     "line 7: key primary_link given twice (first on line 6)"),
    (HAND.replace("name: stick", "name: ../stick"),
     "key name: expected letters, digits, '_', '-' or '.' (it names cache files), found '../stick'"),
    (HAND + "grip_force: .nan\n", "key grip_force: expected a finite number, found nan"),
])
def test_a_bad_hand_file_names_the_file_and_the_key(tmp_path, text, problem):
    assert _problems(_hand(tmp_path, text)) == [problem]


def test_every_problem_of_a_hand_file_at_once(tmp_path):
    path = _hand(tmp_path, HAND.replace("base_link: base\n", "").replace("[0, 0.5]", "[0, 0.5, 1]")
                 .replace("urdf: stick.urdf", "urdf: gone.urdf") + "grip_force: -1\nfingers: 3\n")
    assert _problems(path) == [
        "key base_link is missing",
        "key grip_force: expected a number greater than 0, found -1",
        "unknown key fingers (known keys: urdf, base_link, joints, touch_links, primary_link, primary_contact, "
        "approach, open, eigengrasps, name, links, closing_steps, grip_force)",
    ]  # the whole-file checks (open, urdf) wait for a well-typed file
    path = _hand(tmp_path, HAND.replace("[0, 0.5]", "[0, 0.5, 1]").replace("urdf: stick.urdf", "urdf: gone.urdf"))
    assert _problems(path) == [
        "key open: expected one value for each of the 2 joints (slide, turn), found [0.0, 0.5, 1.0]",
        f"key urdf: file not found: {tmp_path / 'gone.urdf'}",
    ]


def test_unreadable_hand_file(tmp_path):
    assert _problems(tmp_path / "none.yaml") == ["cannot read file: No such file or directory"]


def test_joinery_grasp_with_a_bad_hand_file_exits_2(tmp_path, capsys):
    path = _hand(tmp_path, "[1, 2]\n")
    assert cli.main(["grasp", "screwdriver", "--task", "handover", "--hand", str(path)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"error: command line: 1 problem(s):\n  - --hand {path}: the file: expected a mapping, found a list" in err
