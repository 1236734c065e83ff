"""A Tool Tidy run's start-up: poses out of the arm's reach and a workbench too small for the seed
refused naming the task file and key, before any record (through ``joinery run``, ``cli.main``); the
models a run needs made before its tree starts, each training said with roughly how long; no skill
trains a model inside a tick."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from joinery.errors import SkillError
from joinery.executive.cli import main
from joinery.skills.sim.panda import Panda
from joinery.skills.sim.physics import Physics
from tests.perception.helpers import TINY

from .scripted import ScriptedCell
from .test_settings import _read

ISSUE = """\
# issue 24, item 12: the board of mixed_5.yaml; the look into the cup's pocket stopped 16 mm short
domain: tooltidy
tools: [cup, spoon, brush, screwdriver]
stow: all
board: {centre: [0.41, 0.27], size: [0.44, 0.40]}
seed: 4711
"""


def _task(tmp_path, text: str):
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path


@pytest.fixture
def models(tooltidy, tmp_path, monkeypatch):
    """Tiny default models (real training, seconds), trained afresh into a temporary models directory."""
    monkeypatch.setenv("JOINERY_MODELS", str(tmp_path / "models"))
    monkeypatch.setenv("JOINERY_CACHE", str(tmp_path / "cache"))
    looking = tooltidy.skills.looking
    monkeypatch.setattr(looking, "IDENTIFIER_SETTINGS", replace(looking.IDENTIFIER_SETTINGS, instances=0,
                                                                placements=1, steps=20))
    monkeypatch.setattr(looking, "KEYPOINT_SETTINGS", TINY)
    monkeypatch.setattr(looking, "_MODELS", {})
    return looking


def test_a_handover_point_out_of_reach_is_refused_naming_the_task_file_and_key(tooltidy, tmp_path, capsys):
    path = _task(tmp_path, "domain: tooltidy\ntools: [screwdriver, hammer, cup]\nhandover: [screwdriver]\n"
                           "handover_zone: [0.75, 0.0, 0.6]\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert f"{path}: 1 problem(s)" in error
    assert "key handover_zone: the handover point [0.75, 0.0, 0.6] is out of the Panda's reach" in error
    assert not (tmp_path / "out").exists() and "Traceback" not in error


def test_the_look_into_the_issues_cup_pocket_is_taken_from_the_side_the_arm_reaches(tooltidy, tmp_path):
    settings = _read(tooltidy, {"tools": ["cup", "spoon", "brush", "screwdriver"],
                                "board": {"centre": [0.41, 0.27], "size": [0.44, 0.40]}}, "issue.yaml")
    task = tooltidy.plugin.TidyDomain().load(settings)  # refuses nothing: every pose is reached
    cup = next(p for p in task.pockets if p.tool == "cup_1")
    physics = Physics()
    panda = Panda(physics, visuals="hulls")
    try:
        near, far = tooltidy.cell.reach.look_poses(cup, tooltidy.cell.reach.camera_in_gripper(panda), 0.5)
        assert np.allclose(near.position, [0.197, 0.125, 0.185], atol=5e-4)  # the issue's waypoint
        assert not tooltidy.cell.reach.reaches(panda, near)  # IK stops 16 mm away, as the issue's runs found
        assert tooltidy.cell.reach.reached(panda, (near, far)) is far  # the camera turned half round: reached
    finally:
        panda.close()
        physics.close()


def test_a_pocket_out_of_reach_is_refused_naming_it(tooltidy):
    settings = _read(tooltidy, {"tools": ["screwdriver", "hammer", "spoon"]})
    pockets = tooltidy.scene.board(settings, tooltidy.scene.tools(settings))
    far = pockets[0]
    shift = np.array([0.9 - far.rest.x, -far.rest.y])  # the pocket moved 0.9 m out along x
    moved = replace(far, rest=replace(far.rest, x=0.9, y=0.0), outline=far.outline + shift)
    problems = tooltidy.cell.reach.unreachable(settings, (moved, *pockets[1:]), 0.5)
    assert problems and all(p.startswith("key board: ") for p in problems)
    assert any(f"the look into {far.name}" in p for p in problems)
    assert any(p.startswith(f"key board: above_{far.name} [0.9, 0.0,") for p in problems)
    assert not any(other.name in p for other in pockets[1:] for p in problems)
    assert tooltidy.cell.reach.unreachable(settings, pockets, 0.5) == []


def test_a_run_makes_its_models_first_saying_so_and_a_small_workbench_names_the_task_file(tooltidy, models,
                                                                                          tmp_path, capsys):
    path = _task(tmp_path, "domain: tooltidy\ntools: [screwdriver, hammer, cup]\nhandover: [screwdriver]\n"
                           "workbench: {centre: [0.45, -0.3], size: [0.12, 0.12]}\nseed: 3\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    out, error = capsys.readouterr()
    lines = out.splitlines()
    assert lines[0].startswith("preparing: training the tool identifier (roughly 2.5 min on two cores; stored as "
                               f"{tmp_path / 'models'}")
    assert lines[1].startswith("preparing: the tool identifier trained in ")
    assert lines[2].startswith("preparing: training the screwdriver keypoint network (roughly 10 min")
    assert lines[3].startswith("preparing: the screwdriver keypoint network trained in ") and len(lines) == 4
    assert f"{path}: 1 problem(s)" in error  # not "scene": the task file, and its key
    assert "key workbench: no room for 3 tools 0.03 m apart" in error and "seed 3" in error
    assert not (tmp_path / "out" / "summary.json").exists()
    task = tooltidy.plugin.TidyDomain().load(_read(tooltidy, {"tools": ["screwdriver", "hammer", "cup"],
                                                              "handover": ["screwdriver"]}))
    again: list[str] = []
    task.prepare(again.append)
    assert again == []  # made once: nothing to say


def test_no_skill_trains_a_model_inside_a_tick(tooltidy, models):
    settings = _read(tooltidy, {"tools": ["screwdriver", "hammer", "cup"], "handover": ["screwdriver"]})
    pockets = tooltidy.scene.board(settings, tooltidy.scene.tools(settings))
    context = tooltidy.skills.context.TidyContext(ScriptedCell(tooltidy, settings), tooltidy.perception.belief.Belief(),
                                                  pockets, np.random.default_rng(0))
    with pytest.raises(SkillError, match="the tool identifier is not prepared: the task's prepare"):
        tooltidy.skills.looking.default_perceiver(context)  # what look_f and identify_f perceive with
    assert models._MODELS == {} and not (Path(os.environ["JOINERY_MODELS"])).exists()  # nothing was trained
