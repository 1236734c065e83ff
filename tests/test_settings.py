"""Settings files: YAML read with its problems' lines, parsed into frozen dataclasses with every
problem named by its dotted key."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import pydantic
import pytest
from annotated_types import Ge, Gt, MinLen
from pydantic import AllowInfNan

from joinery.errors import ConfigError, InputError
from joinery.settings import MAX_BYTES, MAX_VALUES, kind, parse, read_yaml, shown
from joinery.skills.sim.settings import SimSettings


def _problems(call, *args) -> list[str]:
    with pytest.raises(ConfigError) as error:
        call(*args)
    return error.value.problems


def _file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "settings.yaml"
    path.write_text(text)
    return path


# ------------------------------------------------------------------ read_yaml


def test_read_yaml_gives_the_data(tmp_path):
    assert read_yaml(_file(tmp_path, "a: 1\nb: [x, 2.5]\n")) == {"a": 1, "b": ["x", 2.5]}
    assert read_yaml(_file(tmp_path, "")) is None


def test_key_given_twice_names_both_lines(tmp_path):
    path = _file(tmp_path, "a: 1\nsection:\n  x: 1\n  y: 2\n  x: 3\na: 2\n")
    with pytest.raises(ConfigError) as error:
        read_yaml(path)
    assert error.value.path == str(path)
    assert error.value.problems == ["line 5: key x given twice (first on line 3)",
                                    "line 6: key a given twice (first on line 1)"]


def test_yaml_syntax_error_has_line_and_column(tmp_path):
    assert _problems(read_yaml, _file(tmp_path, "a: [1, 2\nb: 3\n")) == [
        "line 2, column 2: YAML syntax error: expected ',' or ']', but got ':'"]
    assert _problems(read_yaml, _file(tmp_path, "a: 1\n  b: indent\n")) == [
        "line 2, column 4: YAML syntax error: mapping values are not allowed here"]


def test_unreadable_and_non_utf8_files(tmp_path):
    missing = tmp_path / "missing.yaml"
    with pytest.raises(InputError) as error:
        read_yaml(missing)
    assert error.value.path == str(missing)
    assert error.value.problems == ["cannot read file: No such file or directory"]
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: Gr\xfcn\n".encode("latin-1"))
    assert _problems(read_yaml, latin) == ["not UTF-8 text: invalid start byte at byte 8"]


def test_kind_names_values_for_messages():
    assert [kind(v) for v in (None, True, 3, 2.5, "x", [1], (1,), {"a": 1})] == [
        "null", "a boolean", "an integer", "a number", "a string", "a list", "a list", "a mapping"]


# ------------------------------------------------------------------ parse: the simulation section


def test_simulation_section_parses_into_sim_settings(tmp_path):
    data = read_yaml(_file(tmp_path, "simulation:\n  time_step: 0.002\n  control_rate: 250\n  gui: true\n"
                                     "  camera_target: [0, 0.5, 1]\n"))
    settings = parse(SimSettings, data["simulation"], "task.yaml", "simulation")
    assert settings == SimSettings(time_step=0.002, control_rate=250.0, gui=True, camera_target=(0.0, 0.5, 1.0))
    assert isinstance(settings.control_rate, float) and settings.camera_target == (0.0, 0.5, 1.0)
    assert settings.substeps == 2
    assert parse(SimSettings, None, "task.yaml", "simulation") == SimSettings()  # an empty section


def test_every_problem_of_a_section_at_once_with_its_key(tmp_path):
    path = _file(tmp_path, "simulation:\n  time_step: -1\n  tme_step: 0.1\n  gui: 1\n  solver_iterations: '3'\n"
                           "  frame_every: true\n  gif: yes\n  camera_target: [0, 1]\n")
    with pytest.raises(ConfigError) as error:
        parse(SimSettings, read_yaml(path)["simulation"], str(path), "simulation")
    assert error.value.path == str(path)
    assert sorted(error.value.problems) == sorted([
        "key simulation.time_step: expected a number greater than 0, found -1",
        "unknown key simulation.tme_step (did you mean simulation.time_step?)",
        "key simulation.gui: expected a boolean, found an integer (1)",
        "key simulation.solver_iterations: expected an integer, found a string ('3')",
        "key simulation.frame_every: expected a number, found a boolean (True)",
        "key simulation.camera_target: expected a list of 3 items, found 2 items ([0, 1])",
    ])  # gif: yes is YAML 1.1's true


def test_unknown_key_without_a_close_match_lists_the_known_keys():
    @dataclass(frozen=True)
    class Planner:
        layers: int = 3
        prune: bool = True

    assert _problems(parse, Planner, {"zzz": 1}, "task.yaml", "planner") == [
        "unknown key planner.zzz (known keys: layers, prune)"]
    assert _problems(parse, Planner, {"layer": 2}, "task.yaml") == ["unknown key layer (did you mean layers?)"]


def test_a_string_or_a_float_is_no_integer_and_an_integer_is_a_number():
    @dataclass(frozen=True)
    class Planner:
        layers: int = 3
        time_limit: float | None = 60.0

    assert _problems(parse, Planner, {"layers": "3", "time_limit": "10"}, "task.yaml", "planner") == [
        "key planner.layers: expected an integer, found a string ('3')",
        "key planner.time_limit: expected a number, found a string ('10')"]
    assert _problems(parse, Planner, {"layers": 2.5}, "t.yaml", "planner") == [
        "key planner.layers: expected an integer, found a number (2.5)"]
    planner = parse(Planner, {"layers": 2, "time_limit": 5}, "task.yaml", "planner")
    assert planner == Planner(layers=2, time_limit=5.0) and isinstance(planner.time_limit, float)
    assert parse(Planner, {"time_limit": None}, "task.yaml", "planner").time_limit is None


def test_nan_and_infinities_are_no_numbers_unless_the_field_allows_them(tmp_path):
    @dataclass(frozen=True)
    class Limits:
        low: float = 0.0
        high: Annotated[float, AllowInfNan()] = 1.0

    data = read_yaml(_file(tmp_path, "low: .nan\nhigh: .inf\n"))
    assert _problems(parse, Limits, data, "f.yaml") == ["key low: expected a finite number, found nan"]
    assert _problems(parse, Limits, {"low": float("-inf")}, "f.yaml") == [
        "key low: expected a finite number, found -inf"]
    assert parse(Limits, {"high": float("inf")}, "f.yaml").high == float("inf")


def test_post_init_value_error_names_the_section():
    problems = _problems(parse, SimSettings, {"time_step": 0.01, "control_rate": 240}, "task.yaml", "simulation")
    assert problems == [("key simulation: a control period must be a whole number of physics steps "
                         "(time_step 0.01 s, control_rate 240.0 Hz: 0.416667 steps)")]


@dataclass(frozen=True)
class _Finger:
    name: Annotated[str, MinLen(1)]
    length: Annotated[float, Gt(0)] = 0.05


@dataclass(frozen=True)
class _Hand:
    fingers: Annotated[tuple[_Finger, ...], MinLen(1)]
    palm: _Finger = _Finger("palm")
    grip: Literal["pinch", "power"] = "pinch"
    steps: Annotated[int, Ge(0)] = 40


def test_nested_dataclasses_and_tuples(tmp_path):
    data = read_yaml(_file(tmp_path, "fingers:\n  - {name: thumb}\n  - {name: index, length: 0.07}\n"
                                     "palm: {name: base, length: 0.1}\n"))
    assert parse(_Hand, data, "hand.yaml") == _Hand(fingers=(_Finger("thumb"), _Finger("index", 0.07)),
                                                    palm=_Finger("base", 0.1))


def test_problems_of_nested_dataclasses_name_the_dotted_key(tmp_path):
    path = _file(tmp_path, "fingers:\n  - {name: thumb, length: 0}\n  - {nme: index}\n  - 3\n"
                           "palm: [1]\ngrip: wrap\nsteps: -1\n")
    assert _problems(parse, _Hand, read_yaml(path), str(path), "hand") == [
        "key hand.fingers[0].length: expected a number greater than 0, found 0",
        "key hand.fingers[1].name is missing",
        "unknown key hand.fingers[1].nme (did you mean hand.fingers[1].name?)",
        "key hand.fingers[2]: expected a mapping, found an integer (3)",
        "key hand.palm: expected a mapping, found a list ([1])",
        "key hand.grip: expected 'pinch' or 'power', found 'wrap'",
        "key hand.steps: expected an integer at least 0, found -1",
    ]
    assert _problems(parse, _Hand, {"fingers": [], "palm": {"name": ""}}, "hand.yaml") == [
        "key fingers: expected a non-empty list, found an empty list",
        "key palm.name: expected a non-empty string, found ''"]


def test_data_that_is_no_mapping_and_keys_that_are_no_strings():
    assert _problems(parse, SimSettings, [1, 2], "task.yaml", "simulation") == [
        "key simulation: expected a mapping, found a list ([1, 2])"]
    assert _problems(parse, SimSettings, "fast", "sim.yaml") == [
        "the file: expected a mapping, found a string ('fast')"]
    assert _problems(parse, SimSettings, {1: 2}, "task.yaml", "simulation") == [
        "key simulation: keys must be strings, found an integer (1)"]


def test_problems_go_into_one_config_error_naming_the_source():
    with pytest.raises(ConfigError) as error:
        parse(SimSettings, {"gui": "no", "gif": "no"}, "tasks/d1.yaml", "simulation")
    assert isinstance(error.value, InputError)
    assert error.value.path == "tasks/d1.yaml"
    assert len(error.value.problems) == 2
    assert str(error.value).startswith("tasks/d1.yaml: 2 problem(s):\n  - key simulation.gui")


@dataclass(frozen=True)
class Aliased:
    from_: Annotated[float, pydantic.Field(alias="from")] = 0.0
    to: float = 1.0


def test_a_field_written_under_an_alias_is_named_by_its_alias():
    assert parse(Aliased, {"from": 0.5}, "a.yaml") == Aliased(from_=0.5)
    with pytest.raises(ConfigError) as caught:
        parse(Aliased, {"frm": 0.5, "to": "x"}, "a.yaml", "range")
    assert sorted(caught.value.problems) == ["key range.to: expected a number, found a string ('x')",
                                             "unknown key range.frm (did you mean range.from?)"]


# -- files that are too big, and aliases that stand for billions -----------------------------


BOMB = """domain: beams
beams:
  assembly: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]
  b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]
  c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]
  d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]
  e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]
  f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]
  g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]
  h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]
"""


def test_an_alias_bomb_is_refused_before_it_is_built(tmp_path):
    path = _file(tmp_path, BOMB)
    assert len(BOMB) < 400  # 9 ** 8 values once expanded; line 8 (f) is the first past the bound
    assert _problems(read_yaml, path) == [f"line 8: its aliases expand to more than {MAX_VALUES} values: "
                                          "not a settings file"]


def test_aliases_that_stay_small_are_read(tmp_path):
    data = read_yaml(_file(tmp_path, "a: &point [1, 2, 3]\nb: *point\nc: [*point, *point]\n"))
    assert data == {"a": [1, 2, 3], "b": [1, 2, 3], "c": [[1, 2, 3], [1, 2, 3]]}


def test_a_value_that_contains_itself_is_refused(tmp_path):
    assert _problems(read_yaml, _file(tmp_path, "top: &x\n  inner: *x\n")) == [
        "line 1: a value that contains itself (an alias of its own anchor)"]


def test_a_file_larger_than_a_settings_file_is_refused_unread(tmp_path):
    path = tmp_path / "big.yaml"
    with open(path, "w") as file:
        file.write("x: [")
        file.write("1," * (MAX_BYTES // 2))
        file.write("1]\n")
    assert _problems(read_yaml, path) == [f"the file is larger than {MAX_BYTES // 1024} KiB: not a settings file"]


def test_a_shared_structure_is_shown_without_being_expanded():
    value: list = ["lol"] * 9
    for _ in range(30):  # 9 ** 30 strings, were it expanded
        value = [value] * 9
    text = shown(value)
    assert len(text) <= 60 and text.startswith("[[[")


def test_the_alias_bomb_under_a_beams_key_exits_2_at_once_through_the_command_line(tmp_path, capsys):
    from joinery.executive.cli import main

    path = _file(tmp_path, BOMB)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: 1 problem(s)" in err and "aliases expand to more than" in err and len(err) < 300
