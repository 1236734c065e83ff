"""The built-in skills, each run headless in the simulation from a hand-written D1 sequence."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.errors import SkillError
from joinery.se3 import pose_error
from joinery.skills.api import Skill
from joinery.skills.registry import SkillRegistry
from joinery.skills.sim.motion import LineLimits

from .conftest import FASTEN_C1, PEG_C1, PICK_B4, PLACE_B4, execute, execute_all

BUILTIN = {"move_f", "move_local", "pick_up_f", "putdown_f", "assemble_f_square", "assemble_f_cap",
           "assemble_f_through", "assemble_f_rotate", "fasten", "push"}


def test_move_f_reaches_the_location_pose(context):
    for location in ("above_input_area", "in_b4", "above_input_area", "above_assembly_area", "app_b4"):
        outcome = execute(context, "move_f", location)
        assert outcome.success, outcome.message
        d, a = pose_error(context.world.gripper_pose(), context.location_pose(location))
        assert d < 0.003 and a < np.radians(1)


def test_move_f_to_an_unknown_location_is_misuse(context):
    with pytest.raises(SkillError, match="nowhere"):
        execute(context, "move_f", "nowhere")


def test_move_local_servos_onto_a_location_from_near_it(context):
    from joinery.skills.arm import line_move
    execute_all(context, [("move_f", "above_input_area")])
    near = context.location_pose("above_input_area").shifted(np.array([0.01, -0.008, 0.005]))
    run = line_move(context, near, LineLimits())
    try:
        while True:
            next(run)
            context.world.step()
    except StopIteration:
        pass
    outcome = execute(context, "move_local", "above_input_area")
    assert outcome.success, outcome.message
    assert outcome.data["position_error"] < 0.001


def test_pick_up_f_attaches_the_beam_at_its_location(context):
    execute_all(context, PICK_B4)
    assert context.world.held() == "b4"
    execute_all(context, [("move_f", "above_input_area")])
    assert context.world.pose("b4").position[2] > 0.2  # lifted with the hand


def test_pick_up_f_fails_where_the_object_is_not(context):
    world = context.world
    world.set_pose("b4", world.pose("b4").shifted(np.array([0.0, -0.1, 0.0])))
    execute_all(context, PICK_B4[:2])
    outcome = execute(context, "pick_up_f", "b4l1")
    assert not outcome.success and "nothing to grasp" in outcome.message
    assert world.held() is None


def test_putdown_f_releases_the_object_where_it_is(context):
    execute_all(context, PICK_B4)
    before = context.world.pose("b4")
    outcome = execute(context, "putdown_f", "b4l1")
    assert outcome.success, outcome.message
    assert context.world.held() is None
    assert pose_error(context.world.pose("b4"), before)[0] < 0.001


def test_putdown_f_of_something_not_held_fails(context):
    outcome = execute(context, "putdown_f", "b4l1")
    assert not outcome.success and "holding nothing" in outcome.message


def test_assemble_f_square_brings_b4_to_its_target(context):
    outcomes = execute_all(context, PLACE_B4)
    assemble = outcomes[-2]
    assert assemble.data["seated"] and assemble.data["location"] == "tgt_b4"
    d, a = context.pose_error("b4")
    assert d <= 0.002 and a <= np.radians(2)
    assert "b4" in context.world.seated and context.world.held() is None


def test_assemble_without_the_beam_in_hand_fails(context):
    outcome = execute(context, "assemble_f_square", "b4j1")
    assert not outcome.success and "not holding b4" in outcome.message


def test_fasten_inserts_and_pins_the_peg(context):
    execute_all(context, PLACE_B4 + PEG_C1)
    outcome = execute(context, *FASTEN_C1)
    assert outcome.success, outcome.message
    assert outcome.data["lateral_error"] <= 0.0005 and outcome.data["depth"] >= 0.018
    assert not outcome.data["searched"]
    assert context.world.pinned == {"peg_c1"} and context.world.held() is None


def test_fasten_recovers_from_a_lateral_offset_by_spiral_search(context):
    world = context.world
    execute_all(context, PLACE_B4)
    # Present the peg 1.5 mm off along the gripper's x (the fingers do not centre it that way):
    # the plan believes it is held at the nominal grasp, so it meets the surface beside the hole.
    world.set_pose("peg_c1", world.pose("peg_c1").shifted(np.array([0.0015, 0.0, 0.0])))
    execute_all(context, PEG_C1)
    outcome = execute(context, *FASTEN_C1)
    assert outcome.success, outcome.message
    assert outcome.data["searched"] and outcome.data["search_radius"] >= 0.001
    assert outcome.data["lateral_error"] <= 0.0005
    assert world.pinned == {"peg_c1"}


def test_fasten_with_the_wrong_joints_fails(context):
    outcome = execute(context, "fasten", "b5j1", "b7j5", "peg_c1")
    assert not outcome.success and "pins b4j1 to b7j1" in outcome.message


def test_push_restores_a_beam_displaced_by_five_millimetres(context):
    world = context.world
    execute_all(context, PLACE_B4)
    world.unseat("b4")
    world.set_pose("b4", world.pose("b4").shifted(np.array([0.004, 0.003, 0.0])))
    world.seat("b4")
    assert context.pose_error("b4")[0] == pytest.approx(0.005, abs=1e-4)
    execute_all(context, [("move_f", "app_b4"), ("move_f", "near_tgt_b4")])
    outcome = execute(context, "push", "b4")
    assert outcome.success, outcome.message
    d, a = context.pose_error("b4")
    assert d <= 0.002 and a <= np.radians(2)
    assert "b4" in world.seated and world.held() is None


def test_push_of_an_aligned_beam_does_nothing(context):
    execute_all(context, PLACE_B4)
    outcome = execute(context, "push", "b4")
    assert outcome.success and "already aligned" in outcome.message


def test_the_beams_entry_point_registers_every_beam_skill():
    registry = SkillRegistry.discover()
    assert not registry.load_errors
    builtin = {e["skill"] for e in registry.listing() if e["plugin"] == "beams"}
    assert builtin == BUILTIN
    for name in BUILTIN:
        skill = registry.get(name, "beams")
        assert isinstance(skill, Skill) and skill.name == name and skill.domains == ("beams",)


def test_the_beam_skills_register_inline():
    from joinery.domains.beams import skills as beam_skills
    registry = SkillRegistry()
    registry.add(beam_skills, "beams")
    assert set(registry.entries) == {f"beams/{name}" for name in BUILTIN}


def test_assemble_stops_on_contact_and_does_not_seat(context):
    world = context.world
    execute_all(context, PICK_B4 + [("move_f", "above_input_area"), ("move_f", "above_intermediate_area"),
                                    ("move_f", "above_assembly_area"), ("move_f", "app_b4")])
    # b5 (not connected to b4) lies across the end of b4's insertion path.
    world.set_pose("b5", context.target_pose("b4").shifted(np.array([0.0, 0.04, 0.0])))
    outcome = execute(context, "assemble_f_square", "b4j1")
    assert not outcome.success and "contact force" in outcome.message
    assert not outcome.data["seated"] and "b4" not in world.seated and world.held() == "b4"
