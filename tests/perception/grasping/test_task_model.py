"""Task models on keypoint frames (thesis 4.6.3): Eq. 3 coordinates, expert regions, scoring
new, moved and scaled instances, transfer between classes, errors and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import rankdata

from joinery.errors import ConfigError, PerceptionError
from joinery.perception.evaluation import exposed_samples
from joinery.perception.grasping.heatmap import heatmap_figure
from joinery.perception.grasping.regions import RULES_PATH, TASKS, Rule, load_rules, region_mask
from joinery.perception.grasping.task_model import (
    TaskModel,
    fit_task_model,
    from_spherical,
    score,
    to_spherical,
    transferred,
)
from joinery.perception.objects import OBJECT_CLASSES, make_instance
from tests.perception.helpers import rotation_about


def _auc(scores: np.ndarray, good: np.ndarray) -> float:
    """Probability that a good point outranks a bad one (ties count half)."""
    ranks = rankdata(scores)
    n_good, n_bad = good.sum(), (~good).sum()
    return float((ranks[good].sum() - n_good * (n_good + 1) / 2) / (n_good * n_bad))


def _moved_scaled(seed: int, scale: float = 1.15) -> tuple[np.ndarray, np.ndarray]:
    """A random yaw, then a 0.2–0.5 rad tilt about a horizontal axis, times ``scale``; a shift."""
    rng = np.random.default_rng(seed)
    tilt_axis = rng.uniform(0, 2 * math.pi)
    rotation = (rotation_about([math.cos(tilt_axis), math.sin(tilt_axis), 0.0], rng.uniform(0.2, 0.5))
                @ rotation_about([0.0, 0.0, 1.0], rng.uniform(0, 2 * math.pi)))
    return scale * rotation, rng.normal(0.0, 0.3, 3)


@pytest.fixture(scope="module")
def screwdriver_tool_use() -> TaskModel:
    return fit_task_model("screwdriver", "tool_use")


@pytest.fixture(scope="module")
def cup_handover() -> TaskModel:
    return fit_task_model("cup", "handover")


# --- Eq. 3 spherical coordinates -------------------------------------------------------------

def test_spherical_round_trip() -> None:
    rng = np.random.default_rng(0)
    vectors = np.concatenate([rng.normal(size=(500, 3)),
                              [[-1.0, 1e-9, 0.2], [-1.0, -1e-9, 0.2], [-2.0, 0.0, 0.0],   # θ = ±π seam
                               [1e-7, 0.0, 1.0], [0.0, -1e-7, -3.0], [1e-9, 1e-9, -1.0]]])   # near the poles
    for length in (0.03, 0.2, 1.0):
        coordinates = to_spherical(vectors, length)
        np.testing.assert_allclose(from_spherical(coordinates, length), vectors, atol=1e-9)


def test_spherical_definitions() -> None:
    s = 0.12
    coordinates = to_spherical(np.array([[s, 0, 0], [0, 2 * s, 0], [0, 0, s], [0, 0, -s],
                                         [-s, -s, 0], [-s, 0, 0], [0, 0, 0]]), s)
    expected = [[1, 0, math.pi / 2], [2, math.pi / 2, math.pi / 2], [1, 0, 0], [1, 0, math.pi],
                [math.sqrt(2), -3 * math.pi / 4, math.pi / 2], [1, math.pi, math.pi / 2], [0, 0, 0]]
    np.testing.assert_allclose(coordinates, expected, atol=1e-12)
    vectors = np.random.default_rng(1).normal(size=(50, 3))
    rho, theta, phi = to_spherical(vectors, s).T
    r = np.linalg.norm(vectors, axis=1)
    np.testing.assert_allclose(rho * s, r)                                 # S² = x² + y² + z² on the sphere
    np.testing.assert_allclose(np.tan(theta), vectors[:, 1] / vectors[:, 0])   # tan θ = y / x
    np.testing.assert_allclose(np.cos(phi), vectors[:, 2] / r)             # φ = arccos(z / r)
    assert (theta > -math.pi).all() and (theta <= math.pi).all() and (phi >= 0).all() and (phi <= math.pi).all()
    with pytest.raises(PerceptionError, match="positive link length"):
        to_spherical(vectors, 0.0)


# --- expert regions ------------------------------------------------------------------------------

def _labelled(object_class: str, task: str, count: int = 4000):
    instance = make_instance(object_class, 0)
    points, _, triangles = instance.mesh.sample_surface(count, np.random.default_rng(0))
    parts = instance.mesh.parts[triangles]
    return instance, points, parts, region_mask(instance, task, points, parts)


def test_tasks_cover_every_class_and_every_rule_labels_its_exemplar() -> None:
    assert set(TASKS) == set(OBJECT_CLASSES)
    for object_class, tasks in TASKS.items():
        assert set(tasks) == {"tool_use", "handover"}
        for task in tasks:
            *_, good = _labelled(object_class, task, 2000)
            assert 0.02 < good.mean() < 0.8, (object_class, task, good.mean())


def test_screwdriver_tool_use_is_the_handle_middle() -> None:
    instance, points, parts, good = _labelled("screwdriver", "tool_use")
    handle = instance.mesh.part_names.index("handle")
    assert good.any() and (parts[good] == handle).all()
    a, b = instance.keypoint("handle_end"), instance.keypoint("handle_shaft")
    fraction = (points[good] - a) @ (b - a) / ((b - a) @ (b - a))
    assert fraction.min() >= 0.1 and fraction.max() <= 0.9
    on_handle = parts == handle
    assert good[on_handle].mean() > 0.6                  # most of the handle, the ends excepted


def test_screwdriver_handover_is_the_shaft() -> None:
    instance, _, parts, good = _labelled("screwdriver", "handover")
    assert good.any() and (parts[good] == instance.mesh.part_names.index("shaft")).all()


def test_cup_handover_is_the_upper_body_clear_of_the_handle() -> None:
    instance, points, parts, good = _labelled("cup", "handover")
    height = instance.keypoint("rim_centre")[2]
    assert good.any() and (parts[good] == instance.mesh.part_names.index("body")).all()
    assert points[good, 2].min() >= 0.65 * height - 1e-9
    body_upper = (parts == instance.mesh.part_names.index("body")) & (points[:, 2] > 0.7 * height)
    assert good[body_upper].mean() > 0.8
    near_handle = np.linalg.norm(points[good][:, None] - instance.keypoint("handle_top"), axis=2) < 0.015
    assert not near_handle.any()


def test_parts_found_from_the_nearest_triangle_off_the_surface() -> None:
    instance = make_instance("cup", 0)
    points, normals, triangles = instance.mesh.sample_surface(3000, np.random.default_rng(2))
    given = region_mask(instance, "tool_use", points, instance.mesh.parts[triangles])
    assert (region_mask(instance, "tool_use", points) == given).mean() > 0.99
    lifted = region_mask(instance, "tool_use", points + 0.0015 * normals)     # finger tips just outside
    assert (lifted == given).mean() > 0.97


def test_unknown_class_task_and_part() -> None:
    instance = make_instance("cup", 0)
    with pytest.raises(PerceptionError, match="known: tool_use, handover"):
        region_mask(instance, "juggle", np.zeros((1, 3)))
    with pytest.raises(PerceptionError, match="juggle"):
        fit_task_model("cup", "juggle")
    with pytest.raises(PerceptionError, match="unknown object class"):
        fit_task_model("teapot", "handover")
    with pytest.raises(PerceptionError, match="no part 'spout'"):
        region_mask(instance, "handover", np.zeros((1, 3)), rules=[Rule("spout")])


def test_the_shipped_tasks_file_reads_into_rules() -> None:
    rules, transfer = load_rules(RULES_PATH)
    assert rules["screwdriver"]["tool_use"] == (Rule("handle", ("handle_end", "handle_shaft"), 0.1, 0.9),)
    assert rules["cup"]["handover"] == (Rule("body", z_above=0.65, clear_of="handle", clearance=0.02),)
    assert rules["spoon"]["handover"][1] == Rule("bowl", ("neck", "bowl_tip"), stop=0.6)
    assert transfer["brush"]["screwdriver"]["handle_head"] == "handle_shaft"


def test_a_bad_tasks_file_is_one_config_error_naming_every_key(tmp_path) -> None:
    path = tmp_path / "tasks.yaml"
    path.write_text("classes:\n"
                    "  cup:\n"
                    "    tool_use:\n"
                    "      - {part: handle, colour: red}\n"
                    "      - {part: body, from: 0.2}\n"
                    "      - {part: body, link: [rim_centre], to: high}\n"
                    "transfer:\n"
                    "  brush: {screwdriver: {handle_end: 3}}\n")
    with pytest.raises(ConfigError) as error:
        load_rules(path)
    assert error.value.path == str(path)
    problems = error.value.problems
    assert problems[0].startswith("unknown key classes.cup.tool_use[0].colour")
    assert problems[1:] == ["key classes.cup.tool_use[1]: 'from'/'to' need a 'link'",
                            "key classes.cup.tool_use[2].link: expected a list of 2 items, found 1 item "
                            "(['rim_centre'])",
                            "key classes.cup.tool_use[2].to: expected a number, found a string ('high')",
                            "key transfer.brush.screwdriver.handle_end: expected a string, found an integer (3)"]


def test_an_exemplar_without_good_points_is_an_error() -> None:
    beyond = Rule("handle", ("handle_end", "handle_shaft"), start=2.0, stop=3.0)
    with pytest.raises(PerceptionError, match="screwdriver exemplar has no good points for task 'tool_use'"):
        fit_task_model("screwdriver", "tool_use", samples=500, rules=[beyond])


# --- scoring ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("object_class, task", [("screwdriver", "tool_use"), ("cup", "handover")])
def test_model_ranks_the_region_on_a_new_moved_scaled_instance(object_class: str, task: str,
                                                               request: pytest.FixtureRequest) -> None:
    model = request.getfixturevalue(f"{object_class}_{task}")
    instance = make_instance(object_class, 1003)
    points, _ = exposed_samples(instance.mesh, 4000, np.random.default_rng(5))
    good = region_mask(instance, task, points)
    linear, shift = _moved_scaled(11)
    t = score(model, instance.keypoints @ linear.T + shift, instance.links, points @ linear.T + shift)
    assert t.shape == (len(points),) and (t >= 0).all() and (t <= 1).all()
    assert t[good].mean() >= 3 * t[~good].mean()
    assert _auc(t, good) >= 0.9
    unmoved = score(model, instance.keypoints, instance.links, points)     # a pose and size change is no change
    np.testing.assert_allclose(t, unmoved, atol=1e-6)


def test_screwdriver_tool_use_transfers_to_a_brush_handle(screwdriver_tool_use: TaskModel) -> None:
    model = transferred(screwdriver_tool_use, "brush")
    assert model.object_class == "brush" and model.source_class == "screwdriver"
    brush = make_instance("brush", 1001)
    assert model.keypoint_names == brush.keypoint_names
    points, _ = exposed_samples(brush.mesh, 4000, np.random.default_rng(3))
    parts = brush.mesh.part_names
    nearest = region_mask(brush, "tool_use", points, rules=[Rule("handle")])
    head = region_mask(brush, "tool_use", points, rules=[Rule("head"), Rule("bristles")])
    t = score(model, brush.keypoints, brush.links, points)
    assert nearest.any() and head.any() and set(parts) == {"handle", "head", "bristles"}
    assert t[nearest].mean() >= 3 * t[head].mean()
    assert _auc(t, region_mask(brush, "tool_use", points)) >= 0.9


def test_transfer_needs_a_mapping(screwdriver_tool_use: TaskModel) -> None:
    with pytest.raises(PerceptionError, match="no transfer of screwdriver task models onto 'cup'"):
        transferred(screwdriver_tool_use, "cup")


def test_score_checks_its_inputs(screwdriver_tool_use: TaskModel) -> None:
    instance = make_instance("screwdriver", 4)
    points, _ = exposed_samples(instance.mesh, 300, np.random.default_rng(0))
    with pytest.raises(PerceptionError, match="needs 3 keypoints"):
        score(screwdriver_tool_use, instance.keypoints[:2], instance.links, points)
    with pytest.raises(PerceptionError, match="lacks"):
        score(screwdriver_tool_use, instance.keypoints, instance.links[:1], points)
    reversed_links = tuple((b, a) for a, b in instance.links)
    np.testing.assert_allclose(score(screwdriver_tool_use, instance.keypoints, reversed_links, points),
                               score(screwdriver_tool_use, instance.keypoints, instance.links, points))
    assert score(screwdriver_tool_use, instance.keypoints, instance.links, np.zeros((0, 3))).shape == (0,)


def test_a_whole_cloud_is_scored_point_by_point(cup_handover: TaskModel) -> None:
    """A cloud of about 20k points (its speed is measured by bench/grasping.py, never here)."""
    instance = make_instance("cup", 1000)
    points, _ = exposed_samples(instance.mesh, 20000, np.random.default_rng(0))
    scores = score(cup_handover, instance.keypoints, instance.links, points)
    assert scores.shape == (len(points),) and len(points) > 19000 and np.all(np.isfinite(scores))
    np.testing.assert_allclose(scores[:100], score(cup_handover, instance.keypoints, instance.links, points[:100]))


def test_fitting_is_deterministic_for_a_seed() -> None:
    instance = make_instance("spoon", 1002)
    points, _ = exposed_samples(instance.mesh, 1000, np.random.default_rng(0))
    first, second, other = (fit_task_model("spoon", "tool_use", seed=seed, samples=1200) for seed in (4, 4, 5))
    scores = [score(m, instance.keypoints, instance.links, points) for m in (first, second, other)]
    np.testing.assert_array_equal(scores[0], scores[1])
    assert not np.array_equal(scores[0], scores[2])


def test_heatmap_figure(tmp_path, cup_handover: TaskModel) -> None:
    instance = make_instance("cup", 1001)
    points, _ = exposed_samples(instance.mesh, 800, np.random.default_rng(0))
    path = heatmap_figure([points, points], [np.ones(len(points)), score(cup_handover, instance.keypoints,
                                                                         instance.links, points)],
                          ["labels", "scored"], tmp_path / "maps" / "cup.png")
    assert path.exists() and path.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(PerceptionError, match="as many clouds"):
        heatmap_figure([points], [], ["x"], tmp_path / "bad.png")
