"""The ``joinery plan`` command: an assembly or a task file, output formats and exit codes (0 solved,
1 no plan, 2 bad input)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from joinery.executive.cli import main
from tests.planners._instances import write_unsolvable

SECTIONS = ("abstract sequence", "coarse plan", "fine plan")


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    code = main(["plan", *argv, "--json"])
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert len(lines) == 1, out
    return code, json.loads(lines[0])


def test_d1_prints_the_three_plans(capsys, data):
    code = main(["plan", str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml")])
    out = capsys.readouterr().out
    assert code == 0
    assert out.startswith("d1: solved")
    for title in SECTIONS:
        assert title in out
    assert out.index("abstract sequence") < out.index("coarse plan") < out.index("fine plan")
    assert "b4 -> b5 -> b8" in out


def test_d1_json_has_the_documented_keys(capsys, data):
    code, result = run_json(capsys, str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml"))
    assert code == 0
    assert set(result) == {"task", "domain", "start", "status", "reason", "abstract", "coarse", "fine", "seconds"}
    assert (result["task"], result["domain"], result["start"]) == ("d1", "beams", "initial")
    assert set(result["seconds"]) == {"abstract", "coarse", "fine", "total"}
    assert (result["status"], result["reason"]) == ("solved", None)
    assert [len(result[layer]) for layer in ("abstract", "coarse", "fine")] == [3, 47, 92]
    for layer in ("abstract", "coarse", "fine"):
        entries = result[layer]
        assert all(set(e) == {"step", "action", "args"} for e in entries)
        assert [e["step"] for e in entries] == list(range(1, len(entries) + 1))
        assert all(isinstance(e["action"], str) and all(isinstance(a, str) for a in e["args"]) for e in entries)
    assert result["coarse"][-1] == {"step": 47, "action": "fasten", "args": ["rob0", "b5", "b8", "peg_c4"]}
    assert result["seconds"]["total"] >= result["seconds"]["coarse"] > 0



def test_a_beams_task_file_plans_as_its_assembly_does(capsys, data):
    code, result = run_json(capsys, str(data / "tasks" / "d1.yaml"))
    assert code == 0
    assert (result["task"], result["domain"], result["start"], result["status"]) == ("d1", "beams", "initial", "solved")
    assert [len(result[layer]) for layer in ("abstract", "coarse", "fine")] == [3, 47, 92]
    code = main(["plan", str(data / "tasks" / "d1.yaml")])
    out = capsys.readouterr().out
    assert code == 0 and out.startswith("d1: solved") and all(title in out for title in SECTIONS)
    assert out.rstrip().endswith("planned from the initial state of d1 (domain beams), before any observation: "
                                 "a run plans from what it observes")


def test_the_command_line_overrides_the_task_files_planner(capsys, data, tmp_path):
    task = tmp_path / "d1.yaml"
    task.write_text(f"assembly: {data / 'd1.xml'}\nbeams: {data / 'ramp_beams.xml'}\nobservation: ground_truth\n"
                    "planner: {layers: 2, time_limit: 0.0001}\n")
    code, result = run_json(capsys, str(task))
    assert (code, result["status"]) == (1, "timeout")  # the file's limit
    code, result = run_json(capsys, str(task), "--time-limit", "inf", "--layers", "3")
    assert (code, result["status"], len(result["abstract"])) == (0, "solved", 3)
    code, result = run_json(capsys, str(task), "--time-limit", "inf")
    assert (code, result["status"], result["abstract"]) == (0, "solved", [])  # the file's two layers


@pytest.mark.parametrize(("text", "problem"), [
    ("domain: nowhere\n", "key domain: unknown domain 'nowhere' (installed: beams"),
    ("assembly: missing.xml\nbeams: missing.xml\n", "key assembly: file not found: "),
    ("assembly: a.xml\nbeems: b.xml\n", "unknown key beems (did you mean beams?)"),
    ("max_replans: -1\n", "key max_replans: expected an integer at least 0, found -1"),
    ("- a list\n", "expected a mapping of keys at the top level, found a list"),
])
def test_a_bad_task_file_exits_2_naming_the_file_and_key(capsys, tmp_path, text, problem):
    task = tmp_path / "task.yaml"
    task.write_text(text)
    code = main(["plan", str(task)])
    captured = capsys.readouterr()
    assert (code, captured.out) == (2, "")
    assert f"error: {task}" in captured.err and problem in captured.err


@pytest.mark.parametrize(("argv", "problem"), [
    (["d1.xml"], "an assembly file needs --beams BEAMSET.xml"),
    (["tasks/d1.yaml", "--beams", "ramp_beams.xml"], "--beams is for an assembly file"),
    (["d1.txt"], "expected a task file (.yaml) or an assembly file (.xml), found .txt"),
])
def test_a_bad_command_line_exits_2(capsys, data, argv, problem):
    code = main(["plan", *(str(data / a) if "." in a else a for a in argv)])
    captured = capsys.readouterr()
    assert (code, captured.out) == (2, "") and problem in captured.err


def test_two_layers_have_no_abstract_sequence(capsys, data):
    code, result = run_json(capsys, str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml"), "--layers", "2")
    assert code == 0
    assert (result["status"], result["abstract"], len(result["coarse"])) == ("solved", [], 47)


def test_time_limit_exits_1_with_status_timeout(capsys, data):
    code, result = run_json(capsys, str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml"),
                            "--time-limit", "0.0001")
    assert code == 1
    assert result["status"] == "timeout"
    assert "time limit reached" in result["reason"]


def test_no_sequence_exits_1_naming_the_unplaceable_beams(capsys, tmp_path):
    assembly, beams = write_unsolvable(tmp_path)
    code, result = run_json(capsys, str(assembly), "--beams", str(beams))
    assert code == 1
    assert result["status"] == "unsatisfiable"
    assert result["reason"] == "no assembly sequence exists for cycle: beams that cannot be placed: f"
    assert (result["abstract"], result["coarse"], result["fine"]) == ([], [], [])


def bad_input(capsys, assembly: Path | str, beams: Path | str) -> str:
    code = main(["plan", str(assembly), "--beams", str(beams)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    return captured.err


def test_joint_used_twice_exits_2(capsys, ramp):
    err = bad_input(capsys, ramp / "assembly_hard_1.xml", ramp / "thesis" / "beamset.xml")
    assert f"error: {ramp / 'assembly_hard_1.xml'}" in err
    assert "joint b9j3 is used in two connections: C12 and C15" in err


def test_malformed_xml_exits_2_with_the_line(capsys, tmp_path, data):
    broken = tmp_path / "broken.xml"
    broken.write_text('<?xml version="1.0"?>\n<assembly>\n  <component beam="b7" base="True">\n</assembly>\n')
    err = bad_input(capsys, broken, data / "ramp_beams.xml")
    assert str(broken) in err
    assert "line 4" in err and "malformed XML" in err


@pytest.mark.parametrize("which", ["assembly", "beams"])
def test_missing_file_exits_2(capsys, tmp_path, data, which):
    missing = tmp_path / "missing.xml"
    paths = {"assembly": data / "d1.xml", "beams": data / "ramp_beams.xml", which: missing}
    err = bad_input(capsys, paths["assembly"], paths["beams"])
    assert f"key {which}: file not found: {missing}" in err


def test_console_script_exit_status(tmp_path, data):
    script = Path(sys.executable).with_name("joinery")
    if not script.exists():
        pytest.skip("the joinery console script is not installed in this environment")
    run = subprocess.run([str(script), "plan", str(tmp_path / "missing.xml"), "--beams", str(data / "ramp_beams.xml")],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert str(tmp_path / "missing.xml") in run.stderr
