"""grasping.yaml: the shipped settings, and every problem of a bad file in one ConfigError with its key."""

from __future__ import annotations

from pathlib import Path

import pytest

from joinery.errors import ConfigError
from joinery.perception.grasping.planner import CONFIG, GraspingConfig
from joinery.perception.grasping.scores import ScoreWeights
from joinery.perception.grasping.synthesis import SynthesisSettings

SETTINGS = """weights: {contact: 0.3, recovery: 0.2, task: 0.5}
baseline: {contact: 0.6, recovery: 0.4, task: 0}
functions:
  stability: [centre]
  handover: [model, centre]
synthesis:
  samples: 12
  depths: [0.0, 0.01]
"""


def _load(tmp_path: Path, text: str) -> GraspingConfig:
    path = tmp_path / "grasping.yaml"
    path.write_text(text)
    return GraspingConfig.load(path)


def _problems(tmp_path: Path, text: str) -> list[str]:
    with pytest.raises(ConfigError) as error:
        _load(tmp_path, text)
    assert error.value.path == str(tmp_path / "grasping.yaml")
    return error.value.problems


def test_the_shipped_settings():
    config = GraspingConfig.load(CONFIG)
    assert config.weights == ScoreWeights(0.3, 0.2, 0.5) and config.baseline == ScoreWeights(0.6, 0.4, 0.0)
    assert config.functions == {"stability": ("centre",), "handover": ("model", "centre"),
                                "tool_use": ("model", "centre")}
    assert config.synthesis == SynthesisSettings(samples=48, rolls=8, sampling="task")


def test_a_settings_file(tmp_path):
    config = _load(tmp_path, SETTINGS)
    assert config.baseline.task == 0.0
    assert config.functions["handover"] == ("model", "centre")
    assert config.synthesis == SynthesisSettings(samples=12, depths=(0.0, 0.01))
    assert _load(tmp_path, SETTINGS.split("synthesis:")[0]).synthesis == SynthesisSettings()


def test_every_problem_of_a_settings_file_with_its_key(tmp_path):
    text = (SETTINGS.replace("recovery: 0.2", "recovry: 0.2").replace("[model, centre]", "[model, middle]")
            .replace("samples: 12", "samples: '12'") + "  rols: 3\n")
    assert _problems(tmp_path, text) == [
        "unknown key weights.recovry (did you mean weights.recovery?)",
        "key functions.handover[1]: expected 'model' or 'centre', found 'middle'",
        "key synthesis.samples: expected an integer, found a string ('12')",
        "unknown key synthesis.rols (did you mean synthesis.rolls?)",
    ]


@pytest.mark.parametrize(("change", "problem"), [
    (("functions:\n  stability: [centre]\n  handover: [model, centre]\n", ""), "key functions is missing"),
    (("task: 0}", "task: 0, extra: 1}"), "unknown key baseline.extra (known keys: contact, recovery, task)"),
    (("task: 0.5", "task: -0.5"), "key weights: expected weights of at least 0 with a positive sum, found "
                                  "[0.3, 0.2, -0.5]"),
    (("samples: 12", "sampling: random"), "key synthesis.sampling: expected 'uniform' or 'task', found 'random'"),
    (("[0.0, 0.01]", "0.01"), "key synthesis.depths: expected a list, found a number (0.01)"),
])
def test_a_bad_settings_file(tmp_path, change, problem):
    assert _problems(tmp_path, SETTINGS.replace(*change)) == [problem]


def test_a_settings_file_that_is_no_mapping(tmp_path):
    assert _problems(tmp_path, "- weights\n") == ["the file: expected a mapping, found a list (['weights'])"]
