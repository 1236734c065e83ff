"""Algorithm 1: closing a URDF hand on a cloud, scoring, refinement; the planner and a trial end to end."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from joinery.errors import PerceptionError
from joinery.executive.cli import EXIT_BAD_INPUT, main
from joinery.perception.grasping.hand import Hand
from joinery.perception.grasping.planner import GraspingConfig, plan_task_grasp, tasks_of
from joinery.perception.grasping.scores import ScoreWeights
from joinery.perception.grasping.synthesis import (
    Placement,
    Surface,
    Synthesiser,
    SynthesisSettings,
    contact_normals,
    plan_grasp,
)
from joinery.perception.grasping.trial import run_trial
from joinery.perception.keypoints.training import train
from joinery.perception.objects import make_instance
from joinery.perception.primitives import box
from joinery.perception.psdf import SurfaceCloud
from tests.perception.helpers import TINY

WIDTH = 0.03


@pytest.fixture(scope="module")
def panda() -> Hand:
    return Hand.load("panda")


@pytest.fixture(scope="module")
def box_cloud() -> SurfaceCloud:
    """A 30 x 60 x 40 mm box standing on the table, sampled densely, σ 0.5 mm."""
    mesh = box((WIDTH, 0.06, 0.04), (0.0, 0.0, 0.02))
    points, normals, _ = mesh.sample_surface(12000, np.random.default_rng(0))
    keep = points[:, 2] > 1e-4  # the underside rests on the table: never seen
    return SurfaceCloud(points[keep], normals[keep], np.full(keep.sum(), 0.0005))


def test_closing_on_a_box_stops_when_the_other_finger_reaches_the_far_face(panda, box_cloud):
    synthesiser = Synthesiser(panda, Surface.of(box_cloud), ScoreWeights(0.5, 0.5, 0.0), SynthesisSettings())
    side = Placement(np.array([-WIDTH / 2, 0.0, 0.025]), np.array([-1.0, 0, 0]), roll=np.pi)
    candidate = synthesiser.close(side, 0)
    assert candidate is not None
    assert candidate.hand == "panda" and candidate.placement is side
    assert candidate.pose.axis(2) == pytest.approx([0, 0, -1], abs=1e-9)  # this roll comes from above
    sideways = synthesiser.close(Placement(side.point, side.normal, roll=0.0), 0)
    assert sideways is None  # that roll puts the other finger under the table
    gap = 0.08 * (1 - candidate.amplitude)  # the Panda's pads close from 80 mm along the eigengrasp
    assert gap == pytest.approx(WIDTH - SynthesisSettings().standoff, abs=0.0025)
    assert candidate.contacts[1][0] == pytest.approx(WIDTH / 2, abs=0.002)  # the far face
    assert candidate.contact > 0.9  # both fingers press straight into the faces (Eq. 5)
    assert 0 <= candidate.opening < candidate.amplitude


def test_a_pad_on_the_top_face_needs_a_finger_under_the_table(panda, box_cloud):
    synthesiser = Synthesiser(panda, Surface.of(box_cloud), ScoreWeights(), SynthesisSettings())
    top = Placement(np.array([0.0, 0.0, 0.04]), np.array([0.0, 0, 1.0]), roll=0.0)
    assert synthesiser.close(top, 0) is None


def test_plan_grasp_refines_the_best_candidate_of_the_box(panda, box_cloud):
    plan = plan_grasp(panda, box_cloud, None, ScoreWeights(0.5, 0.5, 0.0),
                      SynthesisSettings(samples=24, rolls=4, sampling="uniform"), seed=1)
    scores = [c.score for c in plan.candidates]
    assert scores == sorted(scores, reverse=True)
    fresh = Synthesiser(panda, Surface.of(box_cloud), ScoreWeights(0.5, 0.5, 0.0), SynthesisSettings())
    assert plan.best.score == pytest.approx(fresh.refine(plan.candidates[0]).score)
    assert plan.best.score >= scores[0]
    assert plan.best.pose.position[2] > 0.04  # the hand stays above the box
    widths = np.ptp(plan.best.contacts, axis=0)
    assert max(widths[0], widths[1]) == pytest.approx(WIDTH, abs=0.004) or widths[1] == pytest.approx(0.06, abs=0.004)


def test_the_three_finger_hand_also_grasps_the_box(box_cloud):
    plan = plan_grasp(Hand.load("three_finger"), box_cloud, None, ScoreWeights(0.5, 0.5, 0.0),
                      SynthesisSettings(samples=24, rolls=4, sampling="uniform"), seed=1)
    assert plan.best.score > 0.3 and len(plan.best.contacts) >= 2


def _top_of_bar(width: float, top: float) -> SurfaceCloud:
    """Only the top face of a flat bar along x (80 mm long): what the cameras see of a spoon's handle."""
    mesh = box((0.08, width, 0.004), (0.0, 0.0, top - 0.002))
    points, normals, _ = mesh.sample_surface(20000, np.random.default_rng(0))
    keep = normals[:, 2] > 0.9
    return SurfaceCloud(points[keep], normals[keep], np.full(keep.sum(), 0.0005))


def test_the_open_rim_of_an_upward_surface_hides_an_upright_wall():
    bar = _top_of_bar(0.014, 0.008)
    normals = contact_normals(bar.points, bar.normals)
    inner = (np.abs(bar.points[:, 1]) < 0.003) & (np.abs(bar.points[:, 0]) < 0.03)
    assert np.allclose(normals[inner], [0, 0, 1])
    for side in (1, -1):
        edge = (side * bar.points[:, 1] > 0.0065) & (np.abs(bar.points[:, 0]) < 0.03)
        assert np.allclose(normals[edge], [0, side, 0], atol=0.2)
    n = np.arange(4000) + 0.5  # a Fibonacci sphere: evenly spread, like marching-cubes vertices
    z, azimuth = 1 - 2 * n / 4000, np.pi * (1 + 5 ** 0.5) * n
    sphere = np.stack([np.sqrt(1 - z**2) * np.cos(azimuth), np.sqrt(1 - z**2) * np.sin(azimuth), z], axis=1)
    assert np.allclose(contact_normals(0.03 * sphere, sphere), sphere)  # a closed surface has no rim


def test_a_flat_bar_seen_only_from_above_is_pinched_across_its_edges(panda):
    plan = plan_grasp(panda, _top_of_bar(0.014, 0.008), None, ScoreWeights(0.5, 0.5, 0.0),
                      SynthesisSettings(samples=24, rolls=4, sampling="uniform"), seed=1)
    across = np.abs(plan.best.contacts[:, 1])
    assert across == pytest.approx([0.007, 0.007], abs=0.002)
    assert plan.best.contact > 0.8  # pressing into the unseen walls, not onto the top


def test_when_the_task_region_holds_no_grasp_the_last_batch_samples_uniformly(panda, box_cloud):
    middle_of_top = (box_cloud.points[:, 2] > 0.039) & (np.abs(box_cloud.points[:, :2]) < 0.008).all(axis=1)
    scores = np.where(middle_of_top, 1.0, 1e-9)[None]
    settings = SynthesisSettings(samples=24, rolls=4, batches=1)
    with pytest.raises(PerceptionError, match="no valid grasp"):
        plan_grasp(panda, box_cloud, scores, ScoreWeights(), settings, seed=1)
    plan = plan_grasp(panda, box_cloud, scores, ScoreWeights(), replace(settings, batches=2), seed=1)
    assert plan.best.contacts[:, 2].max() < 0.039


def test_an_empty_cloud_is_an_error(panda):
    empty = SurfaceCloud(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    with pytest.raises(PerceptionError, match="nothing to grasp"):
        plan_grasp(panda, empty, None, ScoreWeights())


def test_tasks_and_settings():
    assert tasks_of("cup") == ("baseline", "stability", "tool_use", "handover")
    with pytest.raises(PerceptionError, match="teapot"):
        tasks_of("teapot")
    config = GraspingConfig.load()
    assert config.baseline.task == 0 and config.functions["stability"] == ("centre",)


@pytest.fixture(scope="module")
def screwdriver_model():
    return train("screwdriver", TINY, seed=0)


def test_an_unknown_task_is_an_error(panda, screwdriver_model):
    from joinery.perception.scan import scan

    scanned = scan(make_instance("screwdriver", 1000), screwdriver_model, seed=0)
    with pytest.raises(PerceptionError, match="known: baseline"):
        plan_task_grasp(scanned.perceived, "pour", panda)


@pytest.mark.slow
def test_a_baseline_trial_perceives_plans_and_lifts_a_screwdriver(panda, screwdriver_model):
    result = run_trial(make_instance("screwdriver", 1000), "baseline", panda, screwdriver_model, seed=3)
    assert result.lift.stable, result.lift.reason
    assert result.lift.lifted > 0.08
    assert result.plan.seconds > 0 and set(result.suits) == {"tool_use", "handover"}


def test_joinery_grasp_rejects_an_unknown_task(capsys):
    assert main(["grasp", "cup", "--task", "pour"]) == EXIT_BAD_INPUT
    assert "pour" in capsys.readouterr().err


@pytest.mark.slow
def test_joinery_grasp_writes_the_heat_map_grasp_and_lift(tmp_path, screwdriver_model, capsys):
    path = screwdriver_model.save(tmp_path / "screwdriver.pt")
    code = main(["grasp", "screwdriver", "--task", "stability", "--seed", "3", "--model", str(path),
                 "--out", str(tmp_path / "out")])
    assert code in (0, 1)
    record = json.loads((tmp_path / "out" / "grasp.json").read_text())
    assert record["task"] == "stability" and len(record["grasp"]["pose"]) == 4
    assert record["lift"]["reason"] and (tmp_path / "out" / "heatmap.png").stat().st_size > 10_000
    assert "lift test" in capsys.readouterr().out
