"""Training settings and a trained keypoint model: its network, what it was trained on,
and its file (``torch.save`` of a plain dict, no pickled classes).

:meth:`TrainedModel.load` checks everything it reads before it builds the network: a
file torch cannot read (weights only), something that is no mapping, a missing or
unknown key, a wrong type or range (with ``joinery.settings``), settings whose network
does not run (built and run on torch's ``meta`` device, no memory used), weights that are
missing, unexpected, of another shape than the settings give, or not finite. Every
problem is reported in one ``ConfigError`` naming the file and the key.

Model files live in :func:`models_directory` and are named
``<class>-<settings hash>-s<seed>.pt``, so a file is found again only for the settings
and seed that produced it. Weights are never committed: ``joinery train-keypoints``
(``executive.perceive.train_command``) reproduces them.
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Annotated, Any

import torch
from annotated_types import Ge, Gt, MinLen

from joinery.errors import ConfigError, PerceptionError
from joinery.settings import kind, parse

from .network import StackedHourglass

FORMAT = 1
"""Bumped whenever rendering, targets or the network change what a setting means."""


@dataclass(frozen=True)
class TrainSettings:
    """What is rendered and how the network is trained.

    ``instances`` family members (1..instances) plus the exemplar 0, ``views`` crops of
    each; ``steps`` Adam steps of ``batch`` crops, learning rate ``lr`` with a short
    warm-up and cosine decay; a network of ``stacks`` hourglasses of ``depth`` halvings
    and ``channels`` features on ``input_size`` crops, heatmaps of ``heatmap_size``
    (input_size / 2 or / 4) with target Gaussians of ``sigma`` heatmap pixels; detection
    blurs heatmaps with ``blur`` pixels. ``threads`` torch CPU threads (not part of the
    file name; the same seed gives the same weights for the same thread count).
    """

    instances: Annotated[int, Ge(0)] = 24
    views: Annotated[int, Gt(0)] = 48
    steps: Annotated[int, Gt(0)] = 1500
    batch: Annotated[int, Gt(0)] = 16
    lr: Annotated[float, Gt(0)] = 2e-3
    channels: Annotated[int, Ge(2)] = 32
    stacks: Annotated[int, Gt(0)] = 2
    depth: Annotated[int, Gt(0)] = 3
    input_size: Annotated[int, Gt(0)] = 128
    heatmap_size: Annotated[int, Gt(0)] = 32
    sigma: Annotated[float, Gt(0)] = 1.5
    blur: Annotated[float, Ge(0)] = 1.0
    threads: Annotated[int, Gt(0)] = 2

    @property
    def stride(self) -> int:
        return self.input_size // self.heatmap_size

    def key(self) -> str:
        """Short hash of everything that shapes the weights (all but ``threads``)."""
        values = {name: value for name, value in asdict(self).items() if name != "threads"}
        text = repr((FORMAT, sorted(values.items())))
        return hashlib.sha1(text.encode()).hexdigest()[:8]


@dataclass(frozen=True)
class TrainedModel:
    """A network for ``object_class`` (in eval mode) with one heatmap per keypoint name.

    ``losses`` is the mean training loss over each tenth of the steps; ``seconds`` the
    time training took (rendering included).
    """

    object_class: str
    keypoint_names: tuple[str, ...]
    settings: TrainSettings
    seed: int
    network: torch.nn.Module
    losses: tuple[float, ...] = ()
    seconds: float = 0.0

    @property
    def final_loss(self) -> float:
        return self.losses[-1] if self.losses else float("nan")

    def save(self, path: Path) -> Path:
        """Write the model file (through a temporary file and a rename: never half a file under ``path``)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
        torch.save({"format": FORMAT, "object_class": self.object_class,
                    "keypoint_names": list(self.keypoint_names), "settings": asdict(self.settings),
                    "seed": self.seed, "losses": list(self.losses), "seconds": self.seconds,
                    "state": self.network.state_dict()}, partial)
        partial.replace(path)
        return path

    @staticmethod
    def load(path: Path) -> TrainedModel:
        """The model saved at ``path``; ``ConfigError`` naming the file and every problem of it."""
        path = Path(path)
        stored = _read(path)
        state = stored.pop("state", None)
        if isinstance(stored.get("settings"), dict):  # keys of other versions of the settings are ignored
            known = {f.name for f in fields(TrainSettings)}
            stored["settings"] = {k: v for k, v in stored["settings"].items() if k in known}
        problems: list[str] = []
        try:
            data: _ModelFile | None = parse(_ModelFile, stored, str(path))
        except ConfigError as error:
            data, problems = None, error.problems
        if state is None:
            problems.append("key state is missing (the network's weights)")
        if data is not None and state is not None:
            problems += _network_problems(len(data.keypoint_names), data.settings, state)
        if problems or data is None or state is None:
            raise ConfigError(str(path), problems)
        network = build_network(len(data.keypoint_names), data.settings)
        network.load_state_dict(state)
        network.eval()
        return TrainedModel(data.object_class, data.keypoint_names, data.settings, data.seed, network,
                            data.losses, data.seconds)


@dataclass(frozen=True)
class _ModelFile:
    """A model file as :meth:`TrainedModel.save` writes it, but for ``state`` (the weights)."""

    format: int
    object_class: Annotated[str, MinLen(1)]
    keypoint_names: Annotated[tuple[Annotated[str, MinLen(1)], ...], MinLen(1)]
    settings: TrainSettings
    seed: Annotated[int, Ge(0)]
    losses: tuple[float, ...] = ()
    seconds: Annotated[float, Ge(0)] = 0.0


def _read(path: Path) -> dict[str, Any]:
    """The mapping stored in a model file, its format checked first (the other keys mean what
    this format says)."""
    if not path.is_file():
        raise ConfigError(str(path), ["is a directory, not a keypoint model file" if path.is_dir()
                                      else "file not found"])
    try:
        stored = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises what its unpickler meets (KeyError for a text file, ...)
        text = re.sub(r"\x1b\[[0-9;]*m", "", str(error))
        unpickler = re.search(r"WeightsUnpickler error:\s*(\S.*)", text)  # the reason of a weights-only failure
        if unpickler and "Unsupported global" in unpickler.group(1):
            raise ConfigError(str(path), ["not a keypoint model file: it holds pickled Python objects, which are "
                                          "never loaded (a model file holds only tensors and plain values)"]) from error
        reason = unpickler.group(1) if unpickler else (text.strip().splitlines() or [""])[0]
        raise ConfigError(str(path), [f"not a keypoint model file: torch cannot read it "
                                      f"({type(error).__name__}: {reason[:160]})"]) from error
    if not isinstance(stored, dict):
        raise ConfigError(str(path), [f"not a keypoint model file: expected a mapping of format, object_class, "
                                      f"keypoint_names, settings, seed and state, found {kind(stored)}"])
    if stored.get("format") != FORMAT:
        found = "no key format" if "format" not in stored else f"format {stored['format']!r}"
        raise ConfigError(str(path), [f"key format: expected keypoint model format {FORMAT}, found {found} "
                                      f"(train the model again with joinery train-keypoints)"])
    return dict(stored)


def _network_problems(keypoints: int, settings: TrainSettings, state: object) -> list[str]:
    """What keeps ``state`` from being the weights of the network the settings describe; the
    network is built and run on torch's ``meta`` device (shapes only, no memory)."""
    try:
        with torch.device("meta"):
            network = build_network(keypoints, settings)
            heatmaps = network(torch.empty(1, 3, settings.input_size, settings.input_size))
    except PerceptionError as error:
        return [f"key settings: {error}"]
    except (RuntimeError, ValueError) as error:
        return [f"key settings: the network they describe cannot run on {settings.input_size} px crops ({error})"]
    size = (1, keypoints, settings.heatmap_size, settings.heatmap_size)
    if [tuple(h.shape) for h in heatmaps] != [size] * settings.stacks:
        return [f"key settings: the network they describe gives heatmaps of {[tuple(h.shape) for h in heatmaps]}, "
                f"not {settings.stacks} of {size}"]
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                              for k, v in state.items()):
        return [f"key state: expected a mapping of parameter names to tensors, found {kind(state)}"]
    expected = network.state_dict()
    problems = []
    missing, unexpected = sorted(set(expected) - set(state)), sorted(set(state) - set(expected))
    if missing:
        problems.append(f"key state: {len(missing)} weight(s) missing ({_few(missing)}) for the network of the "
                        f"settings and the {keypoints} keypoint_names")
    if unexpected:
        problems.append(f"key state: {len(unexpected)} unexpected weight(s) ({_few(unexpected)})")
    shared = sorted(set(expected) & set(state))
    shapes = [f"{name} {tuple(state[name].shape)}, not {tuple(expected[name].shape)}" for name in shared
              if tuple(state[name].shape) != tuple(expected[name].shape)]
    if shapes:
        problems.append(f"key state: {len(shapes)} weight(s) of another shape than the settings and the "
                        f"{keypoints} keypoint_names give ({_few(shapes)})")
    infinite = [name for name in shared if state[name].is_floating_point()
                and state[name].shape == expected[name].shape and not bool(torch.isfinite(state[name]).all())]
    if infinite:
        problems.append(f"key state: {len(infinite)} weight(s) hold NaN or infinite values ({_few(infinite)})")
    return problems


def _few(names: list[str], count: int = 3) -> str:
    return "; ".join(names[:count]) + (f", ... {len(names) - count} more" if len(names) > count else "")


def build_network(keypoints: int, settings: TrainSettings) -> StackedHourglass:
    if settings.input_size % settings.heatmap_size or settings.stride not in (2, 4):
        raise PerceptionError(f"heatmap size {settings.heatmap_size} must be input size "
                              f"{settings.input_size} / 2 or / 4")
    return StackedHourglass(keypoints, settings.channels, settings.stacks, settings.depth, settings.stride)


def models_directory() -> Path:
    """``$JOINERY_MODELS`` or else ``~/.cache/joinery/keypoints``."""
    configured = os.environ.get("JOINERY_MODELS")
    return Path(configured) if configured else Path.home() / ".cache" / "joinery" / "keypoints"


def model_path(object_class: str, settings: TrainSettings, seed: int, directory: Path | None = None) -> Path:
    return Path(directory or models_directory()) / f"{object_class}-{settings.key()}-s{seed}.pt"
