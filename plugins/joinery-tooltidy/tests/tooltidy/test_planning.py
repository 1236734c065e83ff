"""Tool Tidy planning: the unexplored workbench plans a perception, observed scenes plan with
3 and 2 layers (validated by replay inside ``plan_task``), a goal no observed tool answers
is unsatisfiable with a reason."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import PlanStatus
from joinery.se3 import Pose

from .test_belief import _tool
from .test_sensing import cell, put_arm
from .test_settings import _read, _section


def _planning(tooltidy, name: str, seed: int = 0, uncertain: int = 0, drop: str | None = None):
    settings = _read(tooltidy, _section(name))
    scene = tooltidy.scene.layout(settings, seed)
    model = tooltidy.planning.model
    seen = tuple(model.ObservedTool(t.name, t.object_class, p, i < uncertain)
                 for i, (t, p) in enumerate(zip(scene.tools, scene.poses, strict=True)) if t.object_class != drop)
    return tooltidy.planning.task.TidyPlanning(model.TidyModel(settings, scene.pockets, model.Observation(seen)))


def test_unexplored_workbench_plans_perceive(tooltidy):
    settings = _read(tooltidy, _section("tidy_4"))
    scene = tooltidy.scene.layout(settings, 0)
    planning = tooltidy.planning.task.TidyPlanning(tooltidy.planning.model.TidyModel(settings, scene.pockets, None))
    result = plan_task(planning)
    assert result.status is PlanStatus.SOLVED
    assert [str(a) for a in result.abstract] == ["perceive(workbench)"]
    assert [str(a) for a in result.coarse] == ["move(rob, workbench)", "perceive(rob, workbench)"]
    assert [a.name for a in result.fine] == ["move_f", "look_f", "move_f", "look_f", "move_f", "look_f"]


def test_a_robot_over_a_pocket_whose_tool_is_forgotten_finds_its_way_out(tooltidy):
    """After a failed stow the workbench is forgotten: the pruned fine layer still has the moves out."""
    from joinery.domains.robot.fluents import loc_f
    from joinery.planners.pipeline import Start
    settings = _read(tooltidy, _section("tidy_4"))
    scene = tooltidy.scene.layout(settings, 0)
    planning = tooltidy.planning.task.TidyPlanning(tooltidy.planning.model.TidyModel(settings, scene.pockets, None))
    fine = frozenset({loc_f("rob", f"in_{scene.pockets[0].name}")})
    result = plan_task(planning, PlanOptions(prune=True), Start(planning.fine_system.project(fine), fine))
    assert result.status is PlanStatus.SOLVED, result.reason
    assert [str(a) for a in result.fine][:3] == [f"move_f(rob, approach_{scene.pockets[0].name})",
                                                f"move_f(rob, above_{scene.pockets[0].name})",
                                                "move_f(rob, above_board)"]


@pytest.mark.slow
@pytest.mark.parametrize("layers", [3, 2])
@pytest.mark.parametrize(("name", "stowed", "handed"), [("tidy_4", 4, 0), ("handover_2", 0, 2), ("mixed_5", 3, 2)])
def test_observed_scenes_plan_and_replay(tooltidy, name, stowed, handed, layers):
    result = plan_task(_planning(tooltidy, name, uncertain=1), PlanOptions(layers=layers))
    assert result.status is PlanStatus.SOLVED, result.reason
    names = [a.name for a in result.coarse]
    assert names.count("stow") == stowed and names.count("hand_over") == handed
    assert names.count("identify") == 1 and "perceive" not in names
    picks = [a for a in result.coarse if a.name == "pick_up_for"]
    after = {a.args[1]: result.coarse[a.step].name for a in picks}  # the action after each pick-up's move
    for pick in picks:
        purpose = pick.args[2]
        assert after[pick.args[1]] == "move"
        nxt = next(a for a in result.coarse[pick.step:] if a.args[1:2] == pick.args[1:2] and a.name != "pick_up_for")
        assert nxt.name == ("stow" if purpose == "stow" else "hand_over")
    fine = [a.name for a in result.fine]
    assert "pick_up_f" not in fine and "putdown_f" not in fine and fine.count("pick_up_for_f") == stowed + handed


def test_pruned_and_unpruned_fine_plans_agree(tooltidy):
    planning = _planning(tooltidy, "handover_2")
    a, b = plan_task(planning, PlanOptions(prune=True)), plan_task(planning, PlanOptions(prune=False))
    assert a.status is b.status is PlanStatus.SOLVED
    assert len(a.fine) == len(b.fine)


@pytest.mark.parametrize("layers", [3, 2])
def test_a_class_not_observed_is_unsatisfiable_with_a_reason(tooltidy, layers):
    result = plan_task(_planning(tooltidy, "tidy_4", drop="hammer"), PlanOptions(layers=layers))
    assert result.status is PlanStatus.UNSATISFIABLE
    assert "hammer" in result.reason


def test_replay_refuses_a_bad_step(tooltidy):
    from joinery.planners.result import Action
    planning = _planning(tooltidy, "tidy_4")
    system = planning.coarse_system
    start = planning.coarse_initial()
    assert system.check(start, Action(1, "stow", ("rob", "spoon_1", "pocket_spoon_1"))) == \
        "not holding spoon_1 to stow it"
    assert system.check(start, Action(1, "pick_up", ("rob", "spoon_1"))) is not None


def test_a_robot_holding_a_tool_where_another_tool_is_stowed_is_not_observed_in_that_pocket(tooltidy):
    """The planner rightly rejects two tools in one pocket: the observer never puts the held tool there
    (after a carry that stopped short near another pocket)."""
    world, context = cell(tooltidy)
    try:
        belief = context.belief
        belief.perceived([replace(_tool(tooltidy, name, p.x, p.y, p.yaw), pocket=world.pockets[name].name)
                          for name, p in zip(world.tools, world.scene.poses, strict=True)])
        held, stowed = list(world.tools)[:2]
        belief.finish(stowed, tooltidy.perception.belief.STOWED)
        grasp = Pose.from_axes(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 0.02]))
        belief.held = tooltidy.perception.belief.HeldGrasp(held, "stow", "stability", grasp)
        model = context.model()
        occupied = model.target(world.pockets[stowed].name)
        put_arm(world, context.location_pose(occupied, model))
        where = tooltidy.observing.robot_location(context, model)
        assert where != occupied and where == model.approach(world.pockets[stowed].name)
    finally:
        world.close()
