"""End to end in simulation: joinery's executive building D1 with the built-in skills."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from joinery.errors import ConfigError
from joinery.executive.config import TaskConfig, task_for
from joinery.executive.run import run_task
from tests.conftest import DATA

pytestmark = pytest.mark.slow


def _config(tmp_path, **changes) -> TaskConfig:
    config = task_for("beams", {"assembly": str(DATA / "d1.xml"), "beams": str(DATA / "ramp_beams.xml")}, DATA)
    simulation = replace(config.simulation, gif=False)
    return replace(config, output=tmp_path, simulation=simulation, **changes)


def _events(path) -> list[dict]:
    return [json.loads(line) for line in (path / "events.jsonl").read_text().splitlines()]


def test_d1_is_built_in_simulation(tmp_path):
    summary = run_task(_config(tmp_path))
    assert summary.status == "complete" and summary.completion == 1.0
    assert summary.counts == {"connections_fastened": 4, "connections_total": 4, "beams_placed": 4, "beams_total": 4}
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["status"] == "complete" and written["seed"] == 0
    assert (tmp_path / "plan.json").is_file() and (tmp_path / "completion.png").is_file()


def test_the_same_seed_gives_the_same_events(tmp_path):
    runs = []
    for name in ("a", "b"):
        run_task(_config(tmp_path / name, faults={"fasten": 0.5}, seed=3))
        runs.append([{k: v for k, v in e.items() if k not in ("t_wall", "seconds")} for e in _events(tmp_path / name)])
    assert runs[0] == runs[1]


def test_injected_fasten_faults_are_recovered_by_replanning(tmp_path):
    summary = run_task(_config(tmp_path, faults={"fasten": 0.5}, seed=3))
    events = _events(tmp_path)
    faults = [e for e in events if e["kind"] == "fault"]
    assert faults and summary.replans >= len(faults)
    assert summary.status == "complete" and summary.reason == "the goal is reached"
    assert summary.failures["fasten"] >= len(faults)  # a fault spoils the action it follows
    assert sum(1 for e in events if e["kind"] == "plan") == summary.replans + 1
    assert events[0]["faults"] == {"fasten": 0.5} and events[-1]["reason"] == "the goal is reached"


def test_a_fault_for_no_skill_is_refused_before_the_record_is_touched(tmp_path):
    earlier = tmp_path / "summary.json"
    earlier.write_text("{}")
    with pytest.raises(ConfigError, match="faults: fastn is not a skill of domain beams"):
        run_task(_config(tmp_path, faults={"fastn": 0.5}))
    assert earlier.read_text() == "{}" and not (tmp_path / "events.jsonl").exists()


def test_ctrl_c_stops_the_run_and_finishes_its_record(tmp_path):
    actions = []

    def progress(text: str) -> None:
        actions.append(text)
        if len(actions) == 12:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_task(_config(tmp_path / "run"), progress=progress)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "incomplete" and summary["reason"] == "interrupted"
    events = _events(tmp_path / "run")
    assert events[-1]["kind"] == "status" and events[-1]["reason"] == "interrupted"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # moved into place, nothing left running


def test_a_bad_tree_is_reported_on_the_console_and_the_earlier_record_is_kept(tmp_path, capsys):
    from joinery.executive.cli import main

    out = tmp_path / "run"
    out.mkdir()
    (out / "events.jsonl").write_text('{"t_sim": 0, "t_wall": 0, "kind": "status"}\n')
    (out / "summary.json").write_text('{"status": "complete"}')
    tree = tmp_path / "tree.yaml"
    tree.write_text("sequence:\n  children: 3\n")
    task = tmp_path / "task.yaml"
    task.write_text(f"assembly: {DATA / 'd1.xml'}\nbeams: {DATA / 'ramp_beams.xml'}\ntree: {tree}\n")
    assert main(["run", str(task), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(tree) in err and "children" in err and "Traceback" not in err
    assert (out / "summary.json").read_text() == '{"status": "complete"}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "task.yaml", "tree.yaml"]
