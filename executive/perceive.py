"""Perception on the command line: ``joinery scan``, ``joinery grasp`` and ``joinery train-keypoints``.

Each command checks its whole command line before any expensive work (training a keypoint
network, rendering, fusing, planning, lifting) and refuses bad input with one
``ConfigError("command line", ...)`` listing every problem, each naming its option (and the
file, for a file), which ``joinery`` reports with exit status 2:

- ``CLASS``: one of the object classes (``train-keypoints``: each once); ``--instance`` at
  least 0; ``--views`` from 2 (triangulation needs two) to :data:`MAX_VIEWS` (the pictures
  draw a panel per view); ``--seed`` from 0 to :data:`MAX_SEED`; ``--steps``,
  ``--eval-instances`` and ``--eval-views`` at least 1;
- ``--task``: a task of the class; ``--transfer-from``: a class whose model of a task with a
  task model is mapped onto CLASS (``transfer:`` in ``tasks.yaml``);
- ``--hand``: a shipped hand, or a hand file whose URDF and meshes read
  (``Hand.load``: every problem of the file, or the first of its URDF);
- ``--model``: a keypoint model file (``TrainedModel.load`` checks its contents) for CLASS
  and its keypoints, loaded before the scan. Without ``--model`` the models directory must
  be usable and a stored default model must load; a missing one is trained only after
  every check has passed;
- ``--out``: a directory that is empty, holds an earlier record of the same command, or can
  be made (``train-keypoints``: a directory for model files); ``grasp`` also needs the body
  cache directory (``$JOINERY_CACHE``).

The files of a scan or a grasp are written into a fresh directory beside ``--out`` and moved
into place at the end (``executive.output``), so a command that fails part-way leaves an
earlier record as it was.
"""

from __future__ import annotations

import argparse
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from joinery.errors import ConfigError, InputError, PerceptionError
from joinery.executive.output import directory_problems, fresh_directory, move_into_place, record_problems, resolved

if TYPE_CHECKING:
    from joinery.perception.grasping.hand import Hand
    from joinery.perception.grasping.trial import TrialResult
    from joinery.perception.keypoints.model import TrainedModel
    from joinery.perception.objects import ObjectInstance
    from joinery.perception.scan import Scan

EXIT_OK, EXIT_NOT_HELD = 0, 1

MAX_VIEWS = 24
"""The most views a scan takes: every view is kept in memory and drawn as a panel of the pictures."""

MAX_SEED = 2**32 - 1
"""The largest seed: every random generator the commands seed (numpy, torch, scikit-learn) takes it."""

SCAN_FILES = ("keypoints.json", "cloud.ply", "uncertainty.png", "keypoints.png")
GRASP_FILES = ("grasp.json", "heatmap.png")
"""The files of a record, the one that marks a directory as holding one first."""



# ------------------------------------------------------------------ commands


def scan_command(args: argparse.Namespace) -> int:
    """``joinery scan``: check the command line, get the keypoint model, scan, write the files."""
    from joinery.perception import scan as scanning

    problems: list[str] = []
    instance = _instance(args.object_class, args.instance, problems)
    _whole_number("--views", args.views, problems, low=2, high=MAX_VIEWS,
                  why="triangulating keypoints needs two views")
    _whole_number("--seed", args.seed, problems, high=MAX_SEED)
    out = Path(args.out) if args.out is not None else Path(f"runs/scan-{args.object_class}-{args.instance}")
    _record_directory(out, SCAN_FILES[0], "scan", problems)
    model = _keypoint_model(args.model, args.object_class, instance, problems)
    _refuse(problems)
    assert instance is not None
    model = model or _train_default_model(instance.object_class)
    result = scanning.scan(instance, model, scanning.ScanSettings(views=args.views), seed=args.seed,
                           every_view=True)
    print(report_scan(result, instance, out))
    return EXIT_OK


def grasp_command(args: argparse.Namespace) -> int:
    """``joinery grasp``: check the command line, load the hand and the keypoint model, run the trial."""
    from joinery.cache import cache_path
    from joinery.perception.grasping import trial

    problems: list[str] = []
    instance = _instance(args.object_class, args.instance, problems)
    task_ok = _task(args.object_class, args.task, problems)
    if args.transfer_from is not None:
        _transfer(args.object_class, args.task if task_ok else None, args.transfer_from, problems)
    _whole_number("--seed", args.seed, problems, high=MAX_SEED)
    hand = _hand(args.hand, problems)
    out = Path(args.out) if args.out is not None else \
        Path(f"runs/grasp-{args.object_class}-{args.task}-{args.instance}")
    _record_directory(out, GRASP_FILES[0], "grasp", problems)
    _directory(_environment("JOINERY_CACHE", "body cache directory", cache_path()), cache_path(), problems)
    model = _keypoint_model(args.model, args.object_class, instance, problems)
    _refuse(problems)
    assert instance is not None and hand is not None
    model = model or _train_default_model(instance.object_class)
    result = trial.run_trial(instance, args.task, hand, model, args.seed, transfer_from=args.transfer_from)
    print(report_grasp(result, args.task, out))
    return EXIT_OK if result.stable else EXIT_NOT_HELD


def train_command(args: argparse.Namespace) -> int:
    """``joinery train-keypoints``: check the command line, then train, save and evaluate each class."""
    from dataclasses import replace

    from joinery.perception.keypoints import evaluate, training
    from joinery.perception.keypoints.model import TrainSettings, model_path, models_directory
    from joinery.perception.objects import OBJECT_CLASSES

    problems: list[str] = []
    for index, name in enumerate(args.classes):
        if name not in OBJECT_CLASSES:
            problems.append(f"CLASS {name}: unknown class; known: {', '.join(OBJECT_CLASSES)}")
        elif name in args.classes[:index]:
            problems.append(f"CLASS {name}: given twice")
    if args.steps is not None:
        _whole_number("--steps", args.steps, problems, low=1)
    _whole_number("--seed", args.seed, problems, high=MAX_SEED)
    _whole_number("--eval-instances", args.eval_instances, problems, low=1)
    _whole_number("--eval-views", args.eval_views, problems, low=1)
    directory = Path(args.out) if args.out is not None else models_directory()
    label = f"--out {directory}" if args.out is not None else \
        _environment("JOINERY_MODELS", "models directory", directory)
    _directory(label, directory, problems)
    _refuse(problems)
    settings = TrainSettings() if args.steps is None else replace(TrainSettings(), steps=args.steps)
    for object_class in args.classes:
        model = training.train(object_class, settings, args.seed)
        path = model.save(model_path(object_class, settings, args.seed, directory))
        score = evaluate.pck(model, object_class, args.eval_instances, args.eval_views, seed=args.seed)
        print(f"{object_class}: loss {model.final_loss:.3g}, trained in {model.seconds:.0f} s, held-out "
              f"PCK@0.1 {score.pck:.3f}, median error {score.median_px:.1f} px "
              f"({score.count} keypoints in {score.views} views) -> {path}", flush=True)
    return EXIT_OK


# ------------------------------------------------------------------ checks


def _refuse(problems: list[str]) -> None:
    if problems:
        raise ConfigError("command line", problems)


def _whole_number(option: str, value: int, problems: list[str], low: int = 0, high: int | None = None,
                  why: str = "") -> None:
    """``value`` (an integer: argparse checked the type) from ``low`` to ``high``."""
    if value < low or (high is not None and value > high):
        bounds = f"at least {low}" if high is None else f"from {low} to {high}"
        problems.append(f"{option} {value}: must be {bounds}" + (f" ({why})" if why else ""))


def _instance(object_class: str, index: int, problems: list[str]) -> ObjectInstance | None:
    """The instance ``index`` of the class; None (and the problems) for an unknown class or a bad index."""
    from joinery.perception.objects import OBJECT_CLASSES, make_instance

    if object_class not in OBJECT_CLASSES:
        problems.append(f"CLASS {object_class}: unknown class; known: {', '.join(OBJECT_CLASSES)}")
    _whole_number("--instance", index, problems)
    if object_class not in OBJECT_CLASSES or index < 0:
        return None
    return make_instance(object_class, index)


def _task(object_class: str, task: str, problems: list[str]) -> bool:
    """Whether ``task`` is a task of the class (False, without a problem, for an unknown class)."""
    from joinery.perception.grasping.planner import tasks_of
    from joinery.perception.objects import OBJECT_CLASSES

    if object_class not in OBJECT_CLASSES:
        return False
    known = tasks_of(object_class)
    if task not in known:
        problems.append(f"--task {task}: unknown task for a {object_class}; known: {', '.join(known)}")
        return False
    return True


def _transfer(object_class: str, task: str | None, source: str, problems: list[str]) -> None:
    """``--transfer-from source``: a known class whose model of ``task`` (a task with a task
    model; None when the task itself is bad) is mapped onto ``object_class``."""
    from joinery.perception.grasping.planner import BASELINE, default_config
    from joinery.perception.grasping.regions import TASKS, TRANSFER
    from joinery.perception.objects import OBJECT_CLASSES

    option = f"--transfer-from {source}"
    if source not in OBJECT_CLASSES:
        problems.append(f"{option}: unknown class; known: {', '.join(OBJECT_CLASSES)}")
        return
    if object_class not in OBJECT_CLASSES:
        return
    if source not in TRANSFER.get(object_class, {}):
        known = [f"{target} from {s}" for target, sources in TRANSFER.items() for s in sources]
        problems.append(f"{option}: no transfer of {source} task models onto a {object_class} (tasks.yaml); "
                        f"known: {', '.join(known)}")
        return
    if task is None:
        return
    functions = () if task == BASELINE else default_config().functions.get(task, ())
    if "model" not in functions:
        scored = " x ".join({"centre": "the centre preference T1"}.get(f, f) for f in functions)
        problems.append(f"{option}: task {task} has no task model "
                        f"({'P3 is ' + scored if scored else 'P1 and P2 only'}): there is nothing to transfer")
    elif task not in TASKS[source]:
        problems.append(f"{option}: a {source} has no task model for {task}; its tasks: {', '.join(TASKS[source])}")


def _hand(value: str, problems: list[str]) -> Hand | None:
    """A shipped hand by name or a hand file; None (and the problems) when it does not load."""
    from joinery.perception.grasping.hand import Hand
    from joinery.perception.grasping.hand_spec import HANDS

    known = sorted(path.stem for path in HANDS.glob("*.yaml"))
    named = not Path(value).suffix and len(Path(value).parts) == 1  # else a path, which Hand.load checks
    if named and value not in known:
        problems.append(f"--hand {value}: unknown hand; known: {', '.join(known)}, or a hand file (.yaml)")
        return None
    try:
        return Hand.load(value)
    except InputError as error:
        where = "" if error.path == value else f"{error.path}: "
        problems += [f"--hand {value}: {where}{problem}" for problem in error.problems]
        return None


def _keypoint_model(option: str | None, object_class: str, instance: ObjectInstance | None,
                    problems: list[str]) -> TrainedModel | None:
    """The ``--model`` file, else the stored default model of the class; None when there is none
    yet (it is trained once every check has passed) or when it cannot be used (the problems)."""
    from joinery.perception.keypoints.model import TrainedModel, TrainSettings, model_path, models_directory

    if option is not None:
        label, path = f"--model {option}", Path(option)
    else:
        directory = models_directory()
        if not _directory(_environment("JOINERY_MODELS", "models directory", directory), directory, problems):
            return None
        if instance is None:
            return None
        path = model_path(object_class, TrainSettings(), 0)
        label = f"keypoint model {path} (the stored default for a {object_class}; delete it to train it again)"
        if not path.is_file():
            return None
    try:
        model = TrainedModel.load(path)
    except InputError as error:
        problems += [f"{label}: {problem}" for problem in error.problems]
        return None
    if instance is None:
        return model
    if model.object_class != instance.object_class:
        problems.append(f"{label}: a keypoint model for a {model.object_class}, not for a {instance.object_class}")
    elif model.keypoint_names != instance.keypoint_names:
        problems.append(f"{label}: keypoints {', '.join(model.keypoint_names)}; a {instance.object_class} has "
                        f"{', '.join(instance.keypoint_names)}")
    return model


def _train_default_model(object_class: str) -> TrainedModel:
    from joinery.perception.keypoints import training
    from joinery.perception.keypoints.model import models_directory

    print(f"training the {object_class} keypoint model first (a few minutes; kept in {models_directory()})",
          flush=True)
    return training.load_or_train(object_class)


def _environment(variable: str, what: str, path: Path) -> str:
    """How a message names a directory that comes from an environment variable or its default."""
    return f"${variable} {path}" if os.environ.get(variable) else f"{what} {path}"


def _directory(label: str, path: Path, problems: list[str]) -> bool:
    """Whether ``path`` is a writable directory or can be made one (else a problem named ``label``)."""
    found = directory_problems(label, path)
    problems += found
    return not found


def _record_directory(out: Path, marker: str, command: str, problems: list[str]) -> None:
    """``--out``: a directory for the command's files that is empty, holds an earlier record of
    the command (its ``marker`` file), or can be made."""
    problems += record_problems(f"--out {out}", out, marker, f"{command} record")


# ------------------------------------------------------------------ records


def _write_record(out: Path, names: tuple[str, ...], write: Callable[[Path], dict[str, Path]]) -> dict[str, Path]:
    """Let ``write`` fill a fresh directory, then move its files (``names``) into ``out``
    (an earlier record's file that this one lacks goes); the files' places in ``out``."""
    fresh: Path | None = None
    out = resolved(out)
    try:
        fresh = fresh_directory(out, "partial")
        paths = write(fresh)
        move_into_place(fresh, out, names)
    except OSError as error:
        raise PerceptionError(f"{out}: cannot write the files ({error})") from error
    finally:
        if fresh is not None:
            shutil.rmtree(fresh, ignore_errors=True)
    return {key: out / path.name for key, path in paths.items()}


def report_scan(scan: Scan, instance: ObjectInstance, out: Path) -> str:
    """Write the scan's files and describe them."""
    from joinery.perception.records import keypoint_record, write_scan

    paths = _write_record(out, SCAN_FILES, lambda directory: write_scan(scan, instance, directory))
    record = keypoint_record(scan, instance)
    lines = [f"{instance.object_class} {instance.index}: {len(scan.views)} views, "
             f"{record['surface']['points']} surface points, median σ {record['surface']['median_sigma_mm']:.2f} mm, "
             f"{scan.seconds:.1f} s"]
    for name, entry in record["keypoints"].items():
        lines.append(f"  {name:<14} {np.round(entry['position'], 4).tolist()}  error {entry['error_mm']:.1f} mm  "
                     f"views {entry['views']}")
    lines += [f"wrote {path}" for path in paths.values()]
    return "\n".join(lines)


def report_grasp(result: TrialResult, task: str, out: Path) -> str:
    """Write the grasp trial's files and describe them."""
    from joinery.perception.grasping.records import grasp_record, write_grasp

    paths = _write_record(out, GRASP_FILES, lambda directory: write_grasp(result, task, directory))
    record = grasp_record(result, task)
    grasp, lift = record["grasp"], record["lift"]
    lines = [f"{record['class']} for {task}: {grasp['candidates']} candidates in {grasp['planning_seconds']:.2f} s, "
             f"best score {grasp['score']:.3f} (P1 {grasp['P1']:.2f}, P2 {grasp['P2']:.2f}, P3 {grasp['P3']:.2f})",
             f"lift test: {'stable' if lift['stable'] else 'not stable'} ({lift['reason']}), "
             f"rose {lift['lifted']:.3f} m",
             "suits: " + ", ".join(f"{name} {'yes' if ok else 'no'}" for name, ok in record["suits"].items())]
    lines += [f"wrote {path}" for path in paths.values()]
    return "\n".join(lines)
