"""Training settings and a trained keypoint model: its network, what it was trained on,
and its file (``torch.save`` of a plain dict, no pickled classes).

Model files live in :func:`models_directory` and are named
``<class>-<settings hash>-s<seed>.pt``, so a file is found again only for the settings
and seed that produced it. Weights are never committed: ``joinery train-keypoints``
(``perception.keypoints.training.main``) reproduces them.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import torch

from joinery.errors import PerceptionError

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

    instances: int = 24
    views: int = 48
    steps: int = 1500
    batch: int = 16
    lr: float = 2e-3
    channels: int = 32
    stacks: int = 2
    depth: int = 3
    input_size: int = 128
    heatmap_size: int = 32
    sigma: float = 1.5
    blur: float = 1.0
    threads: int = 2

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
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save({"format": FORMAT, "object_class": self.object_class,
                    "keypoint_names": list(self.keypoint_names), "settings": asdict(self.settings),
                    "seed": self.seed, "losses": list(self.losses), "seconds": self.seconds,
                    "state": self.network.state_dict()}, path)
        return path

    @staticmethod
    def load(path: Path) -> TrainedModel:
        path = Path(path)
        try:
            stored = torch.load(path, map_location="cpu", weights_only=True)
        except (OSError, RuntimeError) as error:
            raise PerceptionError(f"{path}: cannot read keypoint model ({error})") from error
        if stored.get("format") != FORMAT:
            raise PerceptionError(f"{path}: keypoint model format {stored.get('format')}, expected {FORMAT}")
        known = {f.name for f in fields(TrainSettings)}
        settings = TrainSettings(**{k: v for k, v in stored["settings"].items() if k in known})
        network = build_network(len(stored["keypoint_names"]), settings)
        network.load_state_dict(stored["state"])
        network.eval()
        return TrainedModel(stored["object_class"], tuple(stored["keypoint_names"]), settings, int(stored["seed"]),
                            network, tuple(stored["losses"]), float(stored["seconds"]))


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
