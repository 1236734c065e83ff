"""A knocked beam, tick by tick, in the real cell: the blow moves it physically (its seat
slips), the cameras see it out of place, the executive replans and a push brings it back."""

from __future__ import annotations

import time

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from joinery.executive.config import task_for
from joinery.executive.faults import FaultInjector
from joinery.executive.record import RunRecord, read_events
from joinery.executive.runtime import Runtime
from joinery.executive.tree import build_tree
from joinery.planners.pipeline import PlanOptions
from joinery.se3 import pose_error
from joinery.skills.registry import SkillRegistry
from tests.conftest import DATA


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_a_knocked_beam_is_seen_by_the_cameras_and_pushed_back(tmp_path):
    config = task_for("beams", {"assembly": str(DATA / "d1.xml"), "beams": str(DATA / "ramp_beams.xml"),
                                "observation": "camera"}, DATA)
    task = config.load()
    episode = task.start(config.simulation, 0)
    world = episode.world
    record = RunRecord(tmp_path / "run", sim_clock=lambda: world.time)
    runtime = Runtime(domain="beams", task=task, episode=episode, skills=SkillRegistry.discover(), record=record,
                      options=PlanOptions(), faults=FaultInjector({}, np.random.default_rng(0)))
    tree = build_tree(config)
    tree.setup(timeout=30, runtime=runtime)
    target = episode.skill_context.target_pose("b4")
    knocked_at, events, pushed, actions = None, [], [], 0
    end = time.monotonic() + 300
    try:
        while time.monotonic() < end and tree.root.status not in (Status.SUCCESS, Status.FAILURE):
            steps = world.steps
            tree.tick()
            if world.steps == steps:
                time.sleep(0.001)
            if knocked_at is None and "b4" in world.seated and world.held() is None and not world.is_pinned("b4"):
                assert world.knock("b4", np.array([0.006, 0.005, 0.0])) > 0.005  # its seat slipped
                assert pose_error(world.pose("b4"), target)[0] > 0.005
                knocked_at = len(list(read_events(record.path("events.jsonl"))))
            if runtime.actions_executed == actions:
                continue
            actions = runtime.actions_executed
            events = list(read_events(record.path("events.jsonl")))
            pushed = [e for e in events if e["kind"] == "action_end" and e["action"] == "push(rob0, b4)"
                      and e["status"] == "success"]
            if pushed and _observations(events, after=pushed[0]) and "b4" not in events[-1].get("misaligned", ["b4"]):
                break
        assert knocked_at is not None, "b4 was never seated and let go"
        seen = [e for e in events[knocked_at:] if e["kind"] == "observation" and "b4" in e["misaligned"]]
        assert seen, "the cameras never saw b4 out of place"
        assert any(e["kind"] == "replan" and "misaligned', 'b4'" in e["reason"] for e in events[knocked_at:])
        assert pushed, "b4 was not pushed back"
        d, a = pose_error(world.pose("b4"), target)
        assert d <= 0.002 and a <= np.radians(2), (d, a)
        back = _observations(events, after=pushed[0])
        assert "b4" not in back[-1]["misaligned"] and len(back) <= 3, back  # the cameras see it back in place
    finally:
        if tree.root.status is Status.RUNNING:
            tree.root.stop(Status.INVALID)
        record.close()
        world.close()


def _observations(events: list[dict], after: dict) -> list[dict]:
    """The observation events that follow the event ``after``."""
    return [e for e in events[events.index(after):] if e["kind"] == "observation"]
