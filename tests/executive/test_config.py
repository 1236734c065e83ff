"""Task files: defaults, relative paths, overrides, and errors that name the key and the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from joinery.domains.beams.plugin import BeamSettings
from joinery.errors import ConfigError, InputError
from joinery.executive.config import Overrides, load_task, parse_faults, task_for
from joinery.planners.pipeline import PlanOptions
from joinery.skills.sim.settings import SimSettings
from tests.conftest import DATA


def d1_task(name: str = "d1.xml"):
    return task_for("beams", {"assembly": str(DATA / name), "beams": str(DATA / "ramp_beams.xml")}, DATA)


def write_task(tmp_path: Path, body: str, name: str = "task.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"assembly: {DATA / 'd1.xml'}\nbeams: {DATA / 'ramp_beams.xml'}\n{body}")
    return path


def problems(path: Path) -> list[str]:
    with pytest.raises(ConfigError) as caught:
        load_task(path)
    assert str(path) in str(caught.value)
    assert caught.value.path == str(path)
    return caught.value.problems


def test_a_minimal_task_gets_the_documented_defaults(tmp_path):
    config = load_task(write_task(tmp_path, ""))
    assert config.path == tmp_path / "task.yaml"
    assert config.domain == "beams"
    assert config.task == BeamSettings(DATA / "d1.xml", DATA / "ramp_beams.xml")
    assert config.planner == PlanOptions(layers=3, prune=True, time_limit=60.0)
    assert config.simulation == SimSettings(gui=False, time_step=1 / 240, control_rate=120.0, gif=True,
                                            frame_every=0.5, sim_time_limit=1800.0)
    assert config.simulation.substeps == 2
    assert (config.seed, dict(config.faults), config.max_replans) == (0, {}, 10)
    assert config.output == Path("runs/d1")
    assert config.tree.name == "assembly.yaml" and config.tree.parent.name == "trees"
    assert config.name == "task"


def test_a_task_from_its_domain_keys_has_the_same_defaults(tmp_path):
    config = d1_task("d2.xml")
    assert config.path is None and config.name == "d2"
    assert config.output == Path("runs/d2")
    written = load_task(write_task(tmp_path, ""))
    assert (config.planner, config.simulation, config.tree) == (written.planner, written.simulation, written.tree)


def test_a_planner_section_keeps_the_task_time_limit_unless_it_sets_one(tmp_path):
    assert load_task(write_task(tmp_path, "planner: {layers: 2}\n")).planner == PlanOptions(layers=2, time_limit=60.0)
    assert load_task(write_task(tmp_path, "planner: null\n")).planner == PlanOptions(time_limit=60.0)


def test_every_key_is_read_and_relative_paths_are_relative_to_the_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "my_tree.yaml").write_text("plan: {}\n")
    path = tmp_path / "sub" / "task.yaml"
    path.write_text(f"""
assembly: {DATA / 'd1.xml'}
beams: {DATA / 'ramp_beams.xml'}
planner: {{layers: 2, prune: false, time_limit: null}}
tree: ../my_tree.yaml
seed: 7
simulation: {{gui: true, time_step: 0.002, control_rate: 100, gif: false, frame_every: 1, sim_time_limit: 60}}
faults: {{pick: 0.25, fasten: 0}}
max_replans: 0
output: out/here
""")
    config = load_task(path)
    assert config.planner == PlanOptions(layers=2, prune=False, time_limit=None)
    assert config.tree == tmp_path / "my_tree.yaml"
    assert config.seed == 7
    assert config.simulation == SimSettings(gui=True, time_step=0.002, control_rate=100.0, gif=False, frame_every=1.0,
                                            sim_time_limit=60.0)
    assert config.simulation.substeps == 5
    assert dict(config.faults) == {"pick": 0.25, "fasten": 0.0}
    assert config.max_replans == 0
    assert config.output == tmp_path / "sub" / "out" / "here"


def test_overrides_replace_and_merge(tmp_path):
    path = write_task(tmp_path, "seed: 1\nfaults: {pick: 0.5, place: 0.1}\n")
    config = load_task(path, Overrides(out=Path("elsewhere"), seed=9, gui=True, faults={"pick": 0.0}))
    assert (config.output, config.seed, config.simulation.gui) == (Path("elsewhere"), 9, True)
    assert dict(config.faults) == {"pick": 0.0, "place": 0.1}
    assert load_task(path, Overrides()) == load_task(path)


def test_config_is_frozen_and_json_ready(tmp_path):
    config = load_task(write_task(tmp_path, ""))
    with pytest.raises(AttributeError):
        config.seed = 3  # type: ignore[misc]
    data = config.as_dict()
    assert data["task"]["assembly"] == str(DATA / "d1.xml") and data["planner"]["layers"] == 3
    assert data["domain"] == "beams"


@pytest.mark.parametrize(("body", "expected"), [
    ("sed: 1\n", "unknown key sed (did you mean seed?)"),
    ("planner: {layer: 2}\n", "unknown key planner.layer (did you mean planner.layers?)"),
    ("simulation: {fps: 2}\n", "unknown key simulation.fps (known keys: gui,"),
    ("seed: one\n", "key seed: expected an integer, found a string ('one')"),
    ("seed: 1.5\n", "key seed: expected an integer, found a number (1.5)"),
    ("seed: true\n", "key seed: expected an integer, found a boolean (True)"),
    ("max_replans: -1\n", "key max_replans: expected an integer at least 0, found -1"),
    ("seed: -3\n", "key seed: expected an integer at least 0, found -3"),
    ("planner: {layers: 4}\n", "key planner.layers: expected an integer at most 3, found 4"),
    ("planner: {prune: 'no'}\n", "key planner.prune: expected a boolean, found a string ('no')"),
    ("planner: [1]\n", "key planner: expected a mapping, found a list"),
    ("simulation: {time_step: 0}\n", "key simulation.time_step: expected a number greater than 0, found 0"),
    ("simulation: {gui: 1}\n", "key simulation.gui: expected a boolean, found an integer (1)"),
    ("simulation: {control_rate: 100}\n", "key simulation: a control period must be a whole number"),
    ("faults: {pick: 1.5}\n", "key faults.pick: expected a number at most 1, found 1.5"),
    ("faults: {pick: -0.1}\n", "key faults.pick: expected a number at least 0, found -0.1"),
    ("faults: {pick: often}\n", "key faults.pick: expected a number, found a string ('often')"),
    ("faults: [pick]\n", "key faults: expected a mapping, found a list"),
    ("tree: nowhere.yaml\n", "key tree: file not found: "),
    ("output: 3\n", "key output: expected a string, found an integer (3)"),
    ("planner: {time_limit: .nan}\n", "key planner.time_limit: expected a finite number, found nan"),
    ("domain: bricks\n", "key domain: unknown domain 'bricks' (installed: beams"),
    ("domain: 3\n", "key domain: expected a domain name (a string), found an integer (3)"),
])
def test_each_error_names_the_key_and_the_file(tmp_path, body, expected):
    found = problems(write_task(tmp_path, body))
    assert any(expected in p for p in found), found


def test_missing_files_name_the_key_and_the_path(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text("assembly: ../nowhere/a.xml\nbeams: .\n")
    found = problems(path)
    assert f"key assembly: file not found: {(tmp_path / '../nowhere/a.xml').resolve()}" in found
    assert f"key beams: is not a file: {tmp_path}" in found


def test_required_keys_are_named(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text("seed: 1\n")
    found = problems(path)
    assert any("key assembly is missing" in p for p in found)
    assert any("key beams is missing" in p for p in found)


def test_every_problem_is_listed_at_once(tmp_path):
    found = problems(write_task(tmp_path, "sed: 1\nmax_replans: x\nfaults: {pick: 2}\nplanner: {layers: 1}\n"))
    assert len(found) == 4, found


@pytest.mark.parametrize(("text", "expected"), [
    ("assembly: [a\nbeams: b\n", "line 2, column 6: YAML syntax error"),
    ("seed: 1\n  bad: indent\n", "line 2, column 6: YAML syntax error"),
    ("seed: 1\nseed: 2\n", "line 2: key seed given twice (first on line 1)"),
    ("", "empty task file"),
    ("- a\n- b\n", "expected a mapping of keys at the top level, found a list"),
])
def test_yaml_problems_give_the_line(tmp_path, text, expected):
    path = tmp_path / "task.yaml"
    path.write_text(text)
    found = problems(path)
    assert any(expected in p for p in found), found


def test_unreadable_file_is_bad_input(tmp_path):
    with pytest.raises(InputError, match="cannot read file"):
        load_task(tmp_path / "missing.yaml")


def test_parse_faults():
    assert parse_faults(["pick=0.2", " fasten = 1 "]) == {"pick": 0.2, "fasten": 1.0}
    with pytest.raises(ConfigError) as caught:
        parse_faults(["pick", "=0.1", "place=x", "push=2"])
    assert len(caught.value.problems) == 4
    assert "--faults push=2: probability must be between 0 and 1" in caught.value.problems


def test_overrides_are_checked(tmp_path):
    with pytest.raises(ConfigError, match="--faults pick=3"):
        d1_task().with_overrides(Overrides(faults={"pick": 3}))


def test_a_negative_seed_on_the_command_line_is_refused():
    with pytest.raises(ConfigError, match="--seed -1: must be at least 0"):
        d1_task().with_overrides(Overrides(seed=-1))


def test_a_beams_task_observes_by_camera_unless_told_and_refuses_other_observers(tmp_path):
    assert load_task(write_task(tmp_path, "")).task.observation == "camera"
    assert load_task(write_task(tmp_path, "observation: ground_truth\n", "t.yaml")).task.observation == "ground_truth"
    assert problems(write_task(tmp_path, "observation: lidar\n", "bad.yaml")) == [
        "key observation: expected one of camera, ground_truth, found 'lidar'"]


def test_camera_placements_are_read_and_checked(tmp_path):
    placed = load_task(write_task(tmp_path, "cameras:\n  - {eye: [0.75, -1.05, 0.7], target: [0.15, -0.5, 0]}\n"))
    assert placed.task.cameras == (((0.75, -1.05, 0.7), (0.15, -0.5, 0.0)),)
    bad = "cameras:\n  - {eye: [1, 2], target: [0, 0, 0]}\n  - {eye: [0, 0, 1], target: [0, 0, 1]}\n  - [1, 2]\n"
    assert problems(write_task(tmp_path, bad, "bad.yaml")) == [
        "key cameras, camera 1: eye must be three numbers (m), found [1, 2]",
        "key cameras, camera 2: eye and target are the same point [0.0, 0.0, 1.0]",
        "key cameras, camera 3: expected {eye: [x, y, z], target: [x, y, z]}, found [1, 2]"]
    assert problems(write_task(tmp_path, "cameras: []\n", "none.yaml")) == [
        "key cameras: expected a list of {eye: [x, y, z], target: [x, y, z]}, found []"]


def test_cameras_that_miss_the_beams_are_refused_when_a_run_starts(tmp_path):
    """Before any world is built: a camera looking away sees nothing; beams outside every view."""
    away = ("cameras:\n  - {eye: [0.75, -1.05, 0.7], target: [0.15, -0.5, 0]}\n"
            "  - {eye: [0.95, 0.85, 0.7], target: [0.45, 0.3, 0]}\n  - {eye: [0, 0, 2], target: [0, 0, 3]}\n")
    with pytest.raises(ConfigError) as caught:
        load_task(write_task(tmp_path, away)).load().start(SimSettings(), 0)
    assert caught.value.problems == [
        "key cameras: camera 3 (eye [0.0, 0.0, 2.0], target [0.0, 0.0, 3.0]) sees none of the beams and pegs where "
        "they start or end"]
    assert caught.value.path == str(tmp_path / "task.yaml")
    narrow = "cameras:\n  - {eye: [0.15, -0.5, 0.6], target: [0.15, -0.5, 0]}\n"
    with pytest.raises(ConfigError) as caught:
        load_task(write_task(tmp_path, narrow, "narrow.yaml")).load().start(SimSettings(), 0)
    assert any(p.startswith("key cameras: b5 at in_b5 is outside every camera's view")
               for p in caught.value.problems), \
        caught.value.problems
    assert load_task(write_task(tmp_path, away + "observation: ground_truth\n", "truth.yaml")).load() is not None
