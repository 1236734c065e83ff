"""One Tool Tidy run end to end through the executive (slow): perceive, plan, grasp for what
comes next, stow one tool and hand another over, in the real cell; the record it writes."""

from __future__ import annotations

import json

import pytest

from joinery.domains.api import Preparable
from joinery.executive.config import load_task
from joinery.executive.record import read_events
from joinery.executive.run import run_task

TASK = """\
domain: tooltidy
tools: [screwdriver, hammer, screwdriver]
stow: [hammer]
handover: [screwdriver]
seed: 0
max_replans: 4
output: out
"""


@pytest.mark.slow
def test_a_two_tool_run_stows_one_hands_one_over_and_writes_its_record(tooltidy, tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(TASK)
    config = load_task(path)
    assert config.tree.name == "tree.yaml" and config.tree.parent.name == "joinery_tooltidy"  # the domain's tree
    lines: list[str] = []
    summary = run_task(config, progress=lines.append)
    assert summary.status == "complete" and summary.reason == "the goal is reached"
    assert summary.counts == {"tools_stowed": 1, "tools_total": 1, "handovers_done": 1, "handovers_total": 1}
    audit = summary.audit
    assert audit["tools_stowed"] == 1 and audit["handovers_done"] == 1  # so in truth, not only as observed
    truth = audit["tools"]
    assert truth["hammer_1"]["stowed"] and truth["hammer_1"]["stow_error_mm"] < 10
    assert sum(t["handed"] for t in truth.values()) == 1
    assert all(pair["correct"] for pair in audit["identified"].values()) and len(audit["identified"]) == 3
    out = config.output
    assert {p.name for p in out.iterdir()} >= {"events.jsonl", "plan.json", "summary.json", "run.gif",
                                                "completion.png"}
    events = list(read_events(out / "events.jsonl"))
    kinds = [e["kind"] for e in events]
    assert kinds.count("round") == 1 and summary.replans == 0  # perceive first, then plan with what was seen
    ends = [e for e in events if e["kind"] == "action_end"]
    assert all(e["status"] == "success" for e in ends)
    pick = next(e for e in ends if e["action"].startswith("pick_up_for_f(rob, screwdriver"))
    assert pick["data"]["task"] == "handover"  # looked ahead: the plan hands it over
    assert next(e for e in ends if e["action"].startswith("pick_up_for_f(rob, hammer"))["data"]["task"] == "stability"
    assert json.loads((out / "summary.json").read_text())["handovers_done"] == 1
    assert any(line.startswith("round 2") for line in lines)


def test_a_tool_tidy_task_makes_its_models_before_a_sweep_starts_its_workers(tooltidy, tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(TASK)
    assert isinstance(load_task(path).load(), Preparable)  # each worker would otherwise train them on first use
