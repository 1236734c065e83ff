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
    assert summary.status == "complete"
    assert sum(1 for e in events if e["kind"] == "plan") == summary.replans + 1


def test_a_fault_for_no_skill_is_refused_before_the_record_is_touched(tmp_path):
    earlier = tmp_path / "summary.json"
    earlier.write_text("{}")
    with pytest.raises(ConfigError, match="faults: fastn is not a skill of domain beams"):
        run_task(_config(tmp_path, faults={"fastn": 0.5}))
    assert earlier.read_text() == "{}" and not (tmp_path / "events.jsonl").exists()
