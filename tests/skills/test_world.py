"""SimWorld: bodies from the model, determinism, constraints, sensing."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.domains.beams.cell.scene import PEG_LENGTH, PROFILE
from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.planning.locations import LocationKind
from joinery.domains.beams.skills.context import SkillContext
from joinery.domains.beams.skills.settings import SkillSettings
from joinery.errors import SimulationError
from joinery.se3 import Pose, pose_error
from joinery.skills.sim import SimSettings

from .conftest import PICK_B4, execute_all


def test_d1_world_has_every_body(d1_task):
    with SimWorld(d1_task) as world:
        expected = {"table", "panda", *d1_task.assembly.components, *d1_task.assembly.pegs}
        assert set(world.names) == expected


def test_d1_things_start_at_their_input_poses_and_the_base_at_its_target(d1_task):
    graph = d1_task.graph
    with SimWorld(d1_task) as world:
        for _ in range(60):
            world.step()
        for name in (*d1_task.assembly.movable, *d1_task.assembly.pegs):
            nominal = graph.object_poses[(name, graph.of(name, LocationKind.INPUT))]
            d, a = pose_error(world.pose(name), nominal)
            assert d < 2e-4 and a < 5e-3, (name, d, a)
        base = d1_task.assembly.base
        d, a = pose_error(world.pose(base), graph.object_poses[(base, graph.of(base, LocationKind.TARGET))])
        assert d < 1e-9 and a < 1e-9
        assert world.physics.bullet.getDynamicsInfo(world.body(base).uid, -1)[0] == 0.0


def test_beam_axis_lies_ten_millimetres_above_the_table(d1_task):
    with SimWorld(d1_task) as world:
        for _ in range(60):
            world.step()
        aabb = world.physics.bullet.getAABB(world.body("b4").uid)
        assert aabb[0][2] == pytest.approx(0.0, abs=1.5e-3)
        assert aabb[1][2] == pytest.approx(PROFILE, abs=1.5e-3)


def test_same_seed_gives_identical_trajectories(d1_task):
    runs = []
    for _ in range(2):
        context = SkillContext.create(d1_task, seed=3)
        trace = []
        for name, *args in PICK_B4:
            execute_all(context, [(name, *args)])
            trace.append({n: p.translation + p.rotation for n, p in context.world.poses().items()})
            trace.append(tuple(context.world.panda.q()))
        runs.append(trace)
        context.world.close()
    assert runs[0] == runs[1]


def test_seed_draws_the_input_jitter(d1_task):
    settings = SimSettings(input_jitter=0.002)
    poses = []
    for seed in (1, 1, 2):
        with SimWorld(d1_task, settings, seed) as world:
            poses.append(world.pose("b4").translation)
    assert poses[0] == poses[1] != poses[2]


def test_grasp_needs_both_fingers_at_the_object(d1_task):
    with SimWorld(d1_task) as world:
        assert not world.grasp("b4")  # the hand is far above the input area
        assert world.held() is None


def test_seat_holds_a_beam_and_unseat_frees_it(d1_task):
    with SimWorld(d1_task) as world:
        start = world.pose("b5")
        world.seat("b5")
        assert "b5" in world.seated
        with pytest.raises(SimulationError):
            world.set_pose("b5", start.shifted(np.array([0.0, 0.0, 0.1])))
        world.unseat("b5")
        world.set_pose("b5", start.shifted(np.array([0.0, 0.0, 0.1])))
        for _ in range(120):
            world.step()
        assert world.pose("b5").position[2] == pytest.approx(0.0, abs=2e-3)  # fell back onto the table


def test_contact_force_of_a_resting_beam_is_its_weight(d1_task):
    with SimWorld(d1_task) as world:
        for _ in range(120):
            world.step()
        mass = world.physics.bullet.getDynamicsInfo(world.body("b4").uid, -1)[0]
        assert world.contact_force("b4", "table") == pytest.approx(mass * 9.81, rel=0.05)
        assert world.contact_force_vector("b4")[2] == pytest.approx(mass * 9.81, rel=0.05)


def test_peg_state_is_geometric(d1_task):
    with SimWorld(d1_task) as world:
        world.set_pose("b5", d1_task.graph.object_poses[("b5", "tgt_b5")])
        hole = d1_task.graph.object_poses[("peg_c2", "tgt_peg_c2")]
        world.set_pose("peg_c2", hole)
        state = world.peg_state("peg_c2")
        assert state.in_hole and state.depth == pytest.approx(PROFILE, abs=1e-6)
        assert world.hole_reaction("peg_c2") == 0.0
        world.set_pose("peg_c2", hole.shifted(np.array([0.0015, 0.0, 0.015])))
        state = world.peg_state("peg_c2")
        assert state.lateral_error == pytest.approx(0.0015, abs=1e-6)
        assert state.blocked and world.hole_reaction("peg_c2") > 0
        world.set_pose("peg_c2", hole.shifted(np.array([0.0, 0.0, PEG_LENGTH])))
        assert world.peg_state("peg_c2").depth < 0


def test_pin_joins_the_peg_and_both_beams(d1_task):
    with SimWorld(d1_task) as world:
        world.set_pose("peg_c1", d1_task.graph.object_poses[("peg_c1", "tgt_peg_c1")])
        world.set_pose("b4", d1_task.graph.object_poses[("b4", "tgt_b4")])
        world.pin("peg_c1")
        assert world.pinned == {"peg_c1"} and world.pinned_beams("b4") == ("peg_c1",)
        before = world.pose("peg_c1")
        for _ in range(120):
            world.step()
        assert pose_error(world.pose("peg_c1"), before)[0] < 1e-4


def test_capture_is_an_rgb_image(d1_task):
    with SimWorld(d1_task) as world:
        image = world.capture(64, 48)
        assert image.shape == (48, 64, 3) and image.dtype == np.uint8
        assert image.std() > 0


def test_unknown_body_is_named(d1_task):
    with SimWorld(d1_task) as world:
        with pytest.raises(SimulationError, match="b99"):
            world.pose("b99")


def test_pose_roundtrip_through_set_pose(d1_task):
    with SimWorld(d1_task) as world:
        pose = Pose.translation_only(0.5, 0.3, 0.0)
        world.set_pose("peg_c3", pose)
        assert pose_error(world.pose("peg_c3"), pose)[0] < 1e-9


def test_a_minute_idle_leaves_every_resting_thing_where_it_settled(d4_task):
    """Beams and pegs at rest fall asleep: awake, a standing peg crept about 0.1 mm a
    minute and D4's last pegs were grasped off centre, tipped by the first finger."""
    with SimWorld(d4_task) as world:
        drift = _idle_drift(world, 60.0)
        assert max(drift.values()) < 1e-5, drift


def _idle_drift(world: SimWorld, seconds: float) -> dict[str, float]:
    """How far (m) every beam and peg moves over ``seconds`` idle, after 2 s to settle."""
    for _ in range(round(2.0 / world.dt)):
        world.step()
    settled = world.poses()
    for _ in range(round(seconds / world.dt)):
        world.step()
    return {name: float(np.linalg.norm(pose.position - settled[name].position)) for name, pose in world.poses().items()}


def test_a_teleported_thing_wakes_and_falls(d4_task):
    with SimWorld(d4_task) as world:
        for _ in range(round(3.0 / world.dt)):
            world.step()
        lifted = world.pose("peg_c1").shifted(np.array([0.0, 0.0, 0.05]))
        world.set_pose("peg_c1", lifted)
        for _ in range(round(0.5 / world.dt)):
            world.step()
        assert world.pose("peg_c1").position[2] < PEG_LENGTH / 4  # on the table, standing or toppled


def _seated_at_targets(world: SimWorld, task, beams: tuple[str, ...]) -> None:
    graph = task.graph
    for beam in beams:
        target = graph.object_poses[(beam, graph.owned(beam, LocationKind.TARGET))]
        world.set_pose(beam, target)
        world.seat(beam, at=target)


def test_a_knock_slips_a_seat_and_the_beam_stays_where_it_was_driven(d1_task):
    with SimWorld(d1_task) as world:
        _seated_at_targets(world, d1_task, ("b4",))
        for _ in range(60):
            world.step()
        before, start = world.pose("b4"), world.time
        moved = world.knock("b4", np.array([0.006, -0.004, 0.0]))
        assert world.time > start  # the blow took simulated time
        assert 0.005 < moved <= 0.0073  # the seat held back a little of the 7.2 mm blow
        after = world.pose("b4")
        offset = after.position - before.position
        assert offset[0] > 0.004 and offset[1] < -0.002 and abs(offset[2]) < 2e-4
        assert pose_error(after, before)[1] < np.radians(0.2)
        for _ in range(round(5.0 / world.dt)):
            world.step()
        assert np.linalg.norm(world.pose("b4").position - after.position) < 1e-5  # and stays there
        assert "b4" in world.seated


def test_a_pinned_beam_resists_a_knock(d1_task):
    with SimWorld(d1_task) as world:
        _seated_at_targets(world, d1_task, ("b4",))
        for _ in range(60):
            world.step()
        world.pin("peg_c1")  # b4 to the base beam b7
        before = world.pose("b4")
        assert world.knock("b4", np.array([0.008, 0.0, 0.0])) < 0.0015  # the pin gives a little (0.9 mm)
        for _ in range(round(1.0 / world.dt)):
            world.step()
        assert SkillSettings().placed(*pose_error(world.pose("b4"), before))  # still placed


def test_a_minute_idle_moves_no_seated_beam(d1_task):
    """The seats slip only under a blow: over a minute at rest nothing creeps."""
    with SimWorld(d1_task) as world:
        _seated_at_targets(world, d1_task, ("b4", "b5", "b8"))
        drift = _idle_drift(world, 60.0)
        assert max(drift.values()) < 1e-5, drift
