"""Bad input to ``joinery scan``, ``joinery grasp`` and ``joinery train-keypoints``: one test per
class of bad input, each through ``main()``: exit 2, the option (and the file) named, no
traceback, and none of the expensive work (training, scanning, the grasp trial, evaluation)
started. No keypoint network is trained here: model files are tiny untrained networks saved
by ``TrainedModel.save``.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import torch

from joinery.errors import PerceptionError
from joinery.executive import perceive
from joinery.executive.cli import EXIT_BAD_INPUT, EXIT_FAILURE, main
from joinery.perception.keypoints.model import TrainedModel, build_network
from joinery.perception.objects import make_instance
from tests.perception.helpers import TINY


def _model(path: Path, object_class: str = "cup") -> Path:
    names = make_instance(object_class, 0).keypoint_names
    return TrainedModel(object_class, names, TINY, 0, build_network(len(names), TINY)).save(path)


@pytest.fixture
def work(monkeypatch, tmp_path):
    """Every expensive step replaced by a stand-in that records its call (and fails the command);
    the models directory and the body cache in ``tmp_path``, which is the working directory."""
    calls: list[str] = []

    def expensive(name: str) -> Callable[..., object]:
        def called(*args: object, **kwargs: object) -> object:
            calls.append(name)
            raise PerceptionError(f"stand-in {name} called")
        return called

    from joinery.perception import scan
    from joinery.perception.grasping import trial
    from joinery.perception.keypoints import evaluate, training

    for module, name in ((training, "train"), (scan, "scan"), (scan, "capture"), (trial, "run_trial"),
                         (evaluate, "pck")):
        monkeypatch.setattr(module, name, expensive(name))
    monkeypatch.setenv("JOINERY_MODELS", str(tmp_path / "models"))
    monkeypatch.setenv("JOINERY_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    return calls


def _refused(capsys, calls: list[str], argv: list[str], *named: str) -> str:
    """Run ``joinery argv``; assert exit 2 with every ``named`` text in the message, no traceback
    and no expensive work; the message."""
    code = main(argv)
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT, err
    assert err.startswith("error: command line: "), err
    for text in named:
        assert text in err, (text, err)
    assert "Traceback" not in err
    assert calls == [], f"expensive work started: {calls}"
    return err


# ------------------------------------------------------------------ options


@pytest.mark.parametrize(("argv", "named"), [
    (["scan", "cup", "--views", "0"], "--views 0: must be from 2 to 24"),
    (["scan", "cup", "--views", "1"], "--views 1: must be from 2 to 24 (triangulating keypoints needs two views)"),
    (["scan", "cup", "--views", "25"], "--views 25"),
    (["scan", "cup", "--seed", "-1"], "--seed -1: must be from 0 to 4294967295"),
    (["scan", "cup", "--seed", str(2**32)], f"--seed {2**32}"),
    (["scan", "cup", "--instance", "-1"], "--instance -1: must be at least 0"),
    (["scan", "teapot"], "CLASS teapot: unknown class; known: screwdriver, cup"),
    (["grasp", "cup", "--task", "pour"], "--task pour: unknown task for a cup; known: baseline, stability"),
    (["grasp", "teapot", "--task", "pour"], "CLASS teapot"),
    (["grasp", "cup", "--task", "handover", "--seed", "-5"], "--seed -5"),
    (["grasp", "cup", "--task", "handover", "--hand", "robotiq"], "--hand robotiq: unknown hand; known: panda"),
    (["grasp", "brush", "--task", "tool_use", "--transfer-from", "teapot"], "--transfer-from teapot: unknown class"),
    (["grasp", "cup", "--task", "tool_use", "--transfer-from", "screwdriver"],
     "--transfer-from screwdriver: no transfer of screwdriver task models onto a cup"),
    (["grasp", "brush", "--task", "tool_use", "--transfer-from", "brush"], "--transfer-from brush: no transfer"),
    (["grasp", "brush", "--task", "stability", "--transfer-from", "screwdriver"],
     "--transfer-from screwdriver: task stability has no task model"),
    (["grasp", "brush", "--task", "baseline", "--transfer-from", "screwdriver"], "P1 and P2 only"),
    (["train-keypoints", "teapot"], "CLASS teapot: unknown class"),
    (["train-keypoints", "cup", "spoon", "cup"], "CLASS cup: given twice"),
    (["train-keypoints", "cup", "--steps", "0"], "--steps 0: must be at least 1"),
    (["train-keypoints", "cup", "--seed", "-1"], "--seed -1"),
    (["train-keypoints", "cup", "--eval-instances", "0"], "--eval-instances 0"),
    (["train-keypoints", "cup", "--eval-views", "-2"], "--eval-views -2"),
])
def test_a_bad_option_value_is_refused_before_any_work(capsys, work, argv, named):
    _refused(capsys, work, argv, named)


@pytest.mark.parametrize(("argv", "named"), [
    (["scan", "cup", "--views", "four"], "argument --views: invalid int value: 'four'"),
    (["scan", "cup", "--seed", "1.5"], "argument --seed: invalid int value: '1.5'"),
    (["grasp", "cup"], "the following arguments are required: --task"),
    (["train-keypoints"], "the following arguments are required: CLASS"),
    (["train-keypoints", "cup", "--steps", "nan"], "argument --steps: invalid int value: 'nan'"),
])
def test_a_value_that_is_no_number_is_refused_by_the_parser(capsys, work, argv, named):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    err = capsys.readouterr().err
    assert stop.value.code == EXIT_BAD_INPUT and named in err and "Traceback" not in err
    assert work == []


def test_every_problem_of_a_command_line_at_once(capsys, work, tmp_path):
    (tmp_path / "file").write_text("")
    err = _refused(capsys, work, ["grasp", "brush", "--task", "pour", "--instance", "-3", "--seed", "-1",
                                  "--hand", "robotiq", "--transfer-from", "teapot", "--out", "file",
                                  "--model", "missing.pt"],
                   "--instance -3", "--task pour", "--transfer-from teapot", "--seed -1", "--hand robotiq",
                   "--out file", "--model missing.pt: file not found")
    assert err.startswith("error: command line: 7 problem(s):")


# ------------------------------------------------------------------ keypoint model files


def _edited(path: Path, **changes: object) -> Path:
    stored = torch.load(_model(path), weights_only=True)
    for key, value in changes.items():
        if value is None:
            del stored[key]
        else:
            stored[key] = value
    torch.save(stored, path)
    return path


def _nan_weights(path: Path) -> Path:
    stored = torch.load(_model(path), weights_only=True)
    stored["state"]["heads.0.bias"][0] = float("nan")
    torch.save(stored, path)
    return path


MODEL_FILES: dict[str, tuple[Callable[[Path], Path], str]] = {
    "missing": (lambda path: path, "file not found"),
    "a directory": (lambda path: (path.mkdir(), path)[1], "is a directory, not a keypoint model file"),
    "a text file": (lambda path: (path.write_text("weights\n"), path)[1],
                    "not a keypoint model file: torch cannot read it (UnpicklingError: Unsupported operand 119)"),
    "another text file": (lambda path: (path.write_text("hello\n"), path)[1],
                          "not a keypoint model file: torch cannot read it (KeyError: 101)"),
    "an empty file": (lambda path: (path.write_bytes(b""), path)[1], "not a keypoint model file: torch cannot read"),
    "pickled objects": (lambda path: (torch.save(torch.nn.Linear(2, 2), path), path)[1],
                        "not a keypoint model file: it holds pickled Python objects"),
    "a list": (lambda path: (torch.save([1, 2], path), path)[1],
               "not a keypoint model file: expected a mapping of format"),
    "another format": (lambda path: _edited(path, format=0), "key format: expected keypoint model format 1"),
    "no state": (lambda path: _edited(path, state=None), "key state is missing"),
    "no keypoint names": (lambda path: _edited(path, keypoint_names=None), "key keypoint_names is missing"),
    "settings a string": (lambda path: _edited(path, settings="tiny"), "key settings: expected a mapping"),
    "a negative seed": (lambda path: _edited(path, seed=-1), "key seed: expected an integer at least 0"),
    "weights of another shape": (lambda path: _edited(path, keypoint_names=["a", "b"]),
                                 "key state: 5 weight(s) of another shape"),
    "weights missing": (lambda path: _edited(path, state={}), "key state: 370 weight(s) missing"),
    "a heatmap size the network cannot give": (
        lambda path: _edited(path, settings={**vars(TINY), "heatmap_size": 7}),
        "key settings: heatmap size 7 must be input size 32 / 2 or / 4"),
    "NaN weights": (_nan_weights, "key state: 1 weight(s) hold NaN or infinite values (heads.0.bias)"),
    "a model of another class": (lambda path: _model(path, "screwdriver"),
                                 "a keypoint model for a screwdriver, not for a cup"),
    "another class's keypoints": (lambda path: _edited(path, keypoint_names=list(
        make_instance("cup", 0).keypoint_names[::-1])), "keypoints handle_bottom, handle_outer"),
}


@pytest.mark.parametrize("command", [["scan", "cup"], ["grasp", "cup", "--task", "handover"]])
@pytest.mark.parametrize("case", MODEL_FILES)
def test_a_bad_model_file_is_refused_before_the_scan(capsys, work, tmp_path, command, case):
    make, problem = MODEL_FILES[case]
    path = make(tmp_path / "model.pt")
    _refused(capsys, work, [*command, "--model", str(path)], f"--model {path}: {problem}")


def test_a_broken_stored_default_model_is_named_not_trained_over(capsys, work, tmp_path):
    from joinery.perception.keypoints.model import TrainSettings, model_path

    path = model_path("cup", TrainSettings(), 0)  # in $JOINERY_MODELS (tmp_path / "models")
    path.parent.mkdir(parents=True)
    path.write_text("not a model")
    _refused(capsys, work, ["scan", "cup"], f"keypoint model {path} (the stored default for a cup; delete it to "
                                            "train it again): not a keypoint model file")


def test_a_good_command_line_trains_the_missing_default_model_then_scans(capsys, work, monkeypatch, tmp_path):
    from joinery.perception.keypoints import training

    monkeypatch.setattr(training, "train", lambda object_class, settings, seed: (
        work.append("train"), TrainedModel.load(_model(tmp_path / "tiny.pt", object_class)))[1])
    assert main(["scan", "cup", "--views", "2"]) == EXIT_FAILURE  # the stand-in scan fails
    assert work == ["train", "scan"]
    assert "stand-in scan called" in capsys.readouterr().err
    assert list((tmp_path / "models").glob("cup-*.pt"))  # the trained model is kept
    assert not (tmp_path / "runs").exists()  # nothing written for the failed scan


# ------------------------------------------------------------------ output directories


def _file(tmp: Path) -> Path:
    (tmp / "out").write_text("mine")
    return tmp / "out"


def _other_files(tmp: Path) -> Path:
    (tmp / "out").mkdir()
    (tmp / "out" / "notes.txt").write_text("mine")
    return tmp / "out"


OUTPUTS: dict[str, tuple[Callable[[Path], Path], str, str]] = {  # make, --out, the problem
    "an existing file": (_file, "out", "--out out: is a file, not a directory"),
    "below a file": (_file, "out/scan", "--out out/scan: cannot be made: {tmp}/out is a file"),
    "a directory of other files": (_other_files, "out", "--out out: a directory that is not empty and holds no "
                                                        "{record}: refusing to write into it"),
}


@pytest.mark.parametrize(("command", "record", "case"), [
    *[(["scan", "cup"], "scan record (keypoints.json)", case) for case in OUTPUTS],
    *[(["grasp", "cup", "--task", "handover"], "grasp record (grasp.json)", case) for case in OUTPUTS],
    *[(["train-keypoints", "cup"], "", case) for case in OUTPUTS if case != "a directory of other files"],
])  # (a models directory may hold other files)
def test_an_output_that_cannot_take_the_files_is_refused(capsys, work, tmp_path, command, record, case):
    make, out, problem = OUTPUTS[case]
    made = make(tmp_path)
    before = made.read_text() if made.is_file() else sorted(made.iterdir())
    _refused(capsys, work, [*command, "--out", out], problem.format(tmp=tmp_path, record=record))
    assert before == (made.read_text() if made.is_file() else sorted(made.iterdir()))  # untouched


@pytest.mark.parametrize(("variable", "argv", "named"), [
    ("JOINERY_MODELS", ["scan", "cup"], "$JOINERY_MODELS {}: is a file, not a directory"),
    ("JOINERY_MODELS", ["train-keypoints", "cup"], "$JOINERY_MODELS {}: is a file"),
    ("JOINERY_CACHE", ["grasp", "cup", "--task", "handover"], "$JOINERY_CACHE {}/bodies: cannot be made"),
])
def test_a_directory_from_the_environment_that_is_a_file(capsys, work, monkeypatch, tmp_path, variable, argv, named):
    path = tmp_path / "taken"
    path.write_text("")
    monkeypatch.setenv(variable, str(path))
    _refused(capsys, work, argv, named.format(path))


def test_a_record_is_replaced_only_once_the_new_one_is_written(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name, text in (("grasp.json", "old"), ("heatmap.png", "old"), ("notes.txt", "mine")):
        (out / name).write_text(text)

    def fail(directory: Path) -> dict[str, Path]:
        (directory / "grasp.json").write_text("half")
        raise OSError("disk full")

    with pytest.raises(PerceptionError, match="cannot write the files"):
        perceive._write_record(out, perceive.GRASP_FILES, fail)
    assert sorted(p.name for p in out.iterdir()) == ["grasp.json", "heatmap.png", "notes.txt"]
    assert (out / "grasp.json").read_text() == "old"

    def write(directory: Path) -> dict[str, Path]:
        (directory / "grasp.json").write_text("new")  # this task draws no heat map
        return {"grasp": directory / "grasp.json"}

    assert perceive._write_record(out, perceive.GRASP_FILES, write) == {"grasp": out / "grasp.json"}
    assert sorted(p.name for p in out.iterdir()) == ["grasp.json", "notes.txt"]  # the stale heat map went
    assert (out / "grasp.json").read_text() == "new"


# ------------------------------------------------------------------ hand files


SIMPLE_URDF = """<robot name="stick">
  <link name="base"><collision><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <link name="tip"><collision><geometry>GEOMETRY</geometry></collision></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="tip"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.1"/></joint>
</robot>
"""

SIMPLE_HAND = """urdf: stick.urdf
base_link: base
joints: [slide]
touch_links: [tip, base]
primary_link: tip
primary_contact: {point: [0, 0, 0.01], normal: [0, 0, 1]}
approach: [0, 0, 1]
open: [0]
eigengrasps: [[1]]
"""

HAND_FILES: dict[str, tuple[str, str, str]] = {  # hand file, URDF, the problem
    "a scalar": ("stick\n", "", "the file: expected a mapping, found a string ('stick')"),
    "a list": ("- urdf: stick.urdf\n", "", "the file: expected a mapping, found a list"),
    "keys missing": ("urdf: stick.urdf\n", "", "key base_link is missing"),
    "a wrong type": (SIMPLE_HAND.replace("open: [0]", "open: [zero]"), "", "key open[0]: expected a number"),
    "a missing URDF": (SIMPLE_HAND.replace("stick.urdf", "gone.urdf"), "", "key urdf: file not found"),
    "a URDF that does not parse": (SIMPLE_HAND, "<robot", "stick.urdf: cannot parse the URDF"),
    "a URDF without the touch link": (SIMPLE_HAND, SIMPLE_URDF.replace('"tip"', '"end"'),
                                      "stick.urdf: primary_link 'tip' of hand 'stick' is not a link"),
    "a negative radius": (SIMPLE_HAND, SIMPLE_URDF.replace("GEOMETRY", '<sphere radius="-0.01"/>'),
                          "stick.urdf: <link name='tip'> <collision> 0 <sphere>: radius='-0.01': expected positive"),
    "a missing mesh": (SIMPLE_HAND, SIMPLE_URDF.replace("GEOMETRY", '<mesh filename="tip.stl"/>'),
                       "mesh 'tip.stl' not found"),
    "a mesh cut short": (SIMPLE_HAND, SIMPLE_URDF.replace("GEOMETRY", '<mesh filename="short.stl"/>'),
                         "mesh 'short.stl': binary STL cut short"),
}


@pytest.mark.parametrize("case", HAND_FILES)
def test_a_bad_hand_file_is_refused_before_the_scan(capsys, work, tmp_path, case):
    hand, urdf, problem = HAND_FILES[case]
    path = tmp_path / "stick.yaml"
    path.write_text(hand)
    if urdf:
        (tmp_path / "stick.urdf").write_text(urdf.replace("GEOMETRY", '<sphere radius="0.01"/>'))
    (tmp_path / "short.stl").write_bytes(b"\0" * 80 + (9).to_bytes(4, "little"))
    _refused(capsys, work, ["grasp", "cup", "--task", "handover", "--hand", str(path)], f"--hand {path}: ",
             problem)


@pytest.mark.parametrize("value", ["hand.txt", "hands/panda", "missing.yaml", "."])
def test_a_hand_that_is_no_hand_file(capsys, work, value):
    _refused(capsys, work, ["grasp", "cup", "--task", "handover", "--hand", value], f"--hand {value}: ")


# ------------------------------------------------------------------ the installed command


def test_the_installed_command_prints_one_message_and_exits_2(tmp_path):
    joinery = Path(sys.executable).with_name("joinery")
    (tmp_path / "model.pt").write_text("not a model")
    result = subprocess.run([str(joinery), "scan", "cup", "--views", "0", "--model", str(tmp_path / "model.pt")],
                            capture_output=True, text=True, timeout=120, cwd=tmp_path,
                            env={"PATH": "/usr/bin:/bin", "JOINERY_MODELS": str(tmp_path / "models"),
                                 "HOME": str(tmp_path)})
    assert result.returncode == EXIT_BAD_INPUT, result.stderr
    assert "--views 0" in result.stderr and f"--model {tmp_path / 'model.pt'}" in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert not (tmp_path / "models").exists() and not (tmp_path / "runs").exists()
