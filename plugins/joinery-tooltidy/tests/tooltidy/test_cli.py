"""``joinery plan`` on a Tool Tidy task file: planned from the task's initial state, where the agent
knows no tool, so the plan only perceives the workbench, and the output says so."""

from __future__ import annotations

import json

from joinery.executive.cli import main

from .conftest import TASKS


def test_plan_a_tool_tidy_task_file_before_any_observation(tooltidy, capsys):
    code = main(["plan", str(TASKS / "tidy_4.yaml")])
    out = capsys.readouterr().out
    assert code == 0 and out.startswith("tidy_4: solved")
    assert "abstract sequence (1 steps" in out and "perceive  rob, workbench" in out
    assert out.rstrip().endswith("planned from the initial state of tidy_4:unexplored (domain tooltidy), before "
                                 "any observation: a run plans from what it observes")
    code = main(["plan", str(TASKS / "tidy_4.yaml"), "--json", "--layers", "2"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    assert (result["task"], result["domain"], result["start"], result["status"]) == (
        "tidy_4", "tooltidy", "initial", "solved")
    assert result["abstract"] == []
    assert [(a["action"], a["args"]) for a in result["coarse"]] == [("move", ["rob", "workbench"]),
                                                                    ("perceive", ["rob", "workbench"])]
    assert [a["action"] for a in result["fine"]] == ["move_f", "look_f"] * 3


def test_a_domain_that_writes_no_pddl_is_refused_before_planning(tooltidy, capsys, tmp_path):
    code = main(["plan", str(TASKS / "tidy_4.yaml"), "--pddl", str(tmp_path / "pddl")])
    captured = capsys.readouterr()
    assert (code, captured.out) == (2, "")
    assert f"--pddl {tmp_path / 'pddl'}: domain tooltidy cannot write PDDL" in captured.err
    assert not (tmp_path / "pddl").exists()
