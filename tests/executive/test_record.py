"""The run record: events flushed line by line, plan and summary files, the summary's keys."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from joinery.errors import ConfigError
from joinery.executive.record import EventKind, RunRecord, RunStatus, Summary, read_events

SUMMARY_KEYS = ["status", "completion", "connections_fastened", "connections_total", "beams_placed",
                "beams_total", "actions_executed", "replans", "plans_failed", "failures", "sim_seconds",
                "wall_seconds", "seed", "reason"]


BEAM_COUNTS = {"connections_fastened": 3, "connections_total": 4, "beams_placed": 4, "beams_total": 4}


def summary(**changes) -> Summary:
    values = dict(status="incomplete", completion=0.75, counts=BEAM_COUNTS, actions_executed=80, replans=2,
                  failures={"pick": 1, "fasten": 2}, sim_seconds=412.5, wall_seconds=30.25, seed=7)
    return Summary(**{**values, **changes})


def test_events_are_readable_while_the_file_is_still_open(tmp_path):
    clock = iter([0.0, 1.5, 2.25])
    record = RunRecord(tmp_path / "run", sim_clock=lambda: next(clock))
    kinds = ["plan", "action_start", "action_end"]
    for i, kind in enumerate(kinds):
        record.event(kind, step=i + 1, action="pick", args=("rob0", "b4"))
        lines = record.events_path.read_text().splitlines()  # another reader, file still open
        assert len(lines) == i + 1
        event = json.loads(lines[-1])
        assert list(event)[:3] == ["t_sim", "t_wall", "kind"]
        assert event["kind"] == kind and event["step"] == i + 1 and event["args"] == ["rob0", "b4"]
    events = list(read_events(record.events_path))
    assert [e["t_sim"] for e in events] == [0.0, 1.5, 2.25]
    assert all(e["t_wall"] >= 0 for e in events)
    assert [e["t_wall"] for e in events] == sorted(e["t_wall"] for e in events)
    record.close()
    assert record.events_path == tmp_path / "run" / "events.jsonl" and len(list(read_events(record.events_path))) == 3


def test_every_documented_kind_is_accepted_and_others_are_not(tmp_path):
    assert {k.value for k in EventKind} == {"action_start", "action_end", "observation", "replan", "plan", "error",
                                            "fault", "status", "round", "gif"}
    with RunRecord(tmp_path) as record:
        for kind in EventKind:
            record.event(kind.value)
        with pytest.raises(ValueError, match="explode"):
            record.event("explode")
        with pytest.raises(ValueError, match="t_wall"):
            record.event("status", t_wall=3)
    assert len(list(read_events(record.events_path))) == len(EventKind)
    with pytest.raises(ValueError, match="closed"):
        record.event("status")


def test_payload_of_paths_numpy_and_dataclasses_is_written_as_json(tmp_path):
    with RunRecord(tmp_path) as record:
        event = record.event("observation", t_sim=4.0, where=Path("/a/b"), error=np.float64(0.5),
                             pose=np.arange(3.0), things={"b5", "b4"}, summary=summary())
    written = next(read_events(record.events_path))
    assert written == json.loads(json.dumps(written))
    assert (written["t_sim"], written["where"], written["error"], written["pose"], written["things"]) == \
        (4.0, "/a/b", 0.5, [0.0, 1.0, 2.0], ["b4", "b5"])
    assert written["summary"]["completion"] == 0.75
    assert event["kind"] == "observation"


def test_a_cut_off_last_line_is_skipped(tmp_path):
    path = tmp_path / "events.jsonl"
    path.write_text('{"t_sim": 0, "t_wall": 0, "kind": "plan"}\n{"t_sim": 1, "t_wa')
    assert [e["kind"] for e in read_events(path)] == ["plan"]


def test_plan_and_summary_files_replace_an_earlier_record_only_when_closed(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    for name, text in (("events.jsonl", "{}\n"), ("summary.json", "{}"), ("run.gif", "GIF")):  # an earlier run's
        (out / name).write_text(text)
    record = RunRecord(out)
    record.write_plan({"status": "solved", "fine": [{"step": 1, "action": "move", "args": ["rob0", "l1"]}]})
    assert json.loads(record.plan_path.read_text())["fine"][0]["action"] == "move"
    record.write_summary(summary())
    assert (out / "summary.json").read_text() == "{}" and (out / "run.gif").is_file()  # untouched while running
    data = json.loads(record.summary_path.read_text())
    assert list(data) == SUMMARY_KEYS
    assert data["status"] == "incomplete" and data["completion"] == 0.75
    assert data["failures"] == {"fasten": 2, "pick": 1}
    assert Summary.from_dict(data) == summary()
    record.close()
    assert json.loads((out / "summary.json").read_text()) == data and not (out / "run.gif").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # the fresh directory moved into place
    assert not list(out.glob("*.partial"))


@pytest.mark.parametrize("what", ["file", "foreign directory"])
def test_an_output_that_is_no_record_is_refused_untouched(tmp_path, what):
    out = tmp_path / "out"
    if what == "file":
        out.write_text("mine")
    else:
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="output .*out"):
        RunRecord(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_killed_run_leaves_the_earlier_record_and_its_own(tmp_path):
    out = tmp_path / "run"
    with RunRecord(out) as first:
        first.event("status", message="first")
    second = RunRecord(out)
    second.event("status", message="second")  # never closed: the process died
    assert [e["message"] for e in read_events(out / "events.jsonl")] == ["first"]
    assert [e["message"] for e in read_events(second.events_path)] == ["second"]


def test_summary_has_exactly_the_documented_keys():
    done = summary(status=RunStatus.COMPLETE, completion=1.0, counts={**BEAM_COUNTS, "connections_fastened": 4})
    assert list(done.as_dict()) == SUMMARY_KEYS
    assert done.status == "complete" and done.as_dict()["connections_fastened"] == 4
    other = summary(counts={"blocks_stacked": 1, "blocks_total": 2}).as_dict()
    assert list(other)[:4] == ["status", "completion", "blocks_stacked", "blocks_total"]
    with pytest.raises(ValueError):
        summary(status="finished")


def test_a_domain_audit_is_written_last_and_read_back():
    audited = summary(audit={"tools": {"hammer": {"stowed": True}}})
    data = json.loads(json.dumps(audited.as_dict()))
    assert list(data)[-1] == "audit" and data["audit"]["tools"]["hammer"]["stowed"] is True
    assert Summary.from_dict(data) == audited
    assert "audit" not in summary().as_dict()  # an empty audit is not written
