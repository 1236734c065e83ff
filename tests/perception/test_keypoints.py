"""Keypoint network, training, detection: shapes, learning, determinism, coordinates."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from joinery.errors import PerceptionError
from joinery.perception.camera import D415, Camera, orbit
from joinery.perception.keypoints.cropping import Window, crop_window
from joinery.perception.keypoints.data import training_samples
from joinery.perception.keypoints.detection import detect
from joinery.perception.keypoints.heatmaps import gaussians, peaks
from joinery.perception.keypoints.model import TrainedModel, TrainSettings, model_path
from joinery.perception.keypoints.network import StackedHourglass
from joinery.perception.keypoints.training import load_or_train, train
from joinery.perception.render import View
from tests.perception.helpers import TINY


def test_network_gives_one_heatmap_per_keypoint_and_stack():
    network = StackedHourglass(keypoints=5, channels=16, stacks=2, depth=3, stride=2)
    heatmaps = network(torch.zeros(3, 3, 64, 64))
    assert [tuple(h.shape) for h in heatmaps] == [(3, 5, 32, 32)] * 2
    network = StackedHourglass(keypoints=4, channels=16, stacks=2, depth=3, stride=4)
    assert [tuple(h.shape) for h in network(torch.zeros(1, 3, 128, 128))] == [(1, 4, 32, 32)] * 2


def test_peaks_recover_sub_pixel_gaussian_centres():
    truth = torch.tensor([[[10.3, 20.7], [5.5, 5.5], [17.9, 3.2]]])
    found, heat = peaks(gaussians(truth, 32, 1.5), sigma=1.0)
    assert torch.allclose(found, truth, atol=1e-3)
    assert torch.all(heat > 0.8)


def test_a_few_steps_on_rendered_crops_lower_the_loss():
    settings = TrainSettings(instances=1, views=8, steps=40, batch=8, lr=3e-3, channels=16, depth=2,
                             input_size=64, heatmap_size=32, sigma=2.0)
    model = train("screwdriver", settings, seed=0)
    assert model.keypoint_names == ("handle_end", "handle_shaft", "shaft_tip")
    assert len(model.losses) == 10 and model.losses[-1] < 0.5 * model.losses[0]


def test_training_crops_hold_the_object_and_its_keypoints():
    samples = training_samples("hammer", 1, 4, 64, 16, np.random.default_rng(0))
    assert samples.images.shape == (8, 64, 64, 3) and samples.keypoints.shape == (8, 4, 2)
    assert samples.masks.any(axis=(1, 2)).all()
    assert np.all(samples.images[~samples.masks] == 0)
    assert np.all((samples.keypoints > -1) & (samples.keypoints < 16))


def test_training_is_deterministic_for_a_seed():
    first, second, other = train("cup", TINY, seed=3), train("cup", TINY, seed=3), train("cup", TINY, seed=4)
    same = [torch.equal(a, b) for a, b in zip(first.network.state_dict().values(),
                                                second.network.state_dict().values(), strict=True)]
    assert all(same)
    assert first.losses == second.losses
    assert not all(torch.equal(a, b) for a, b in zip(first.network.state_dict().values(),
                                                      other.network.state_dict().values(), strict=True))


def test_saved_model_loads_with_the_same_weights(tmp_path):
    model = load_or_train("spoon", TINY, seed=1, directory=tmp_path)
    path = model_path("spoon", TINY, 1, tmp_path)
    assert path.is_file()
    loaded = load_or_train("spoon", TINY, seed=1, directory=tmp_path)
    assert loaded.keypoint_names == model.keypoint_names and loaded.settings == TINY
    assert loaded.seconds == model.seconds  # read from the file: a retrained model would take its own time
    for a, b in zip(model.network.state_dict().values(), loaded.network.state_dict().values(), strict=True):
        assert torch.equal(a, b)


class _GaussianAt(torch.nn.Module):
    """A stand-in network whose last stack is a Gaussian at fixed heatmap coordinates."""

    def __init__(self, uv: np.ndarray, size: int):
        super().__init__()
        self.uv, self.size = torch.tensor(uv, dtype=torch.float32)[None], size

    def forward(self, image: torch.Tensor) -> list[torch.Tensor]:
        heat = gaussians(self.uv.expand(len(image), -1, -1), self.size, 1.5)
        return [torch.zeros_like(heat), heat]


def _view(mask: np.ndarray) -> View:
    camera = Camera(D415, orbit(np.zeros(3), 0.5, 0, 45))
    zeros = np.zeros(mask.shape, dtype=np.float32)
    return View(camera, zeros, mask, np.where(mask, 0, -1), zeros,
                np.full((*mask.shape, 3), 128, dtype=np.uint8))


def test_detection_maps_heatmap_peaks_back_to_full_image_pixels():
    settings = TrainSettings(input_size=128, heatmap_size=32)
    mask = np.zeros((D415.height, D415.width), dtype=bool)
    mask[200:420, 500:650] = True
    view = _view(mask)
    window = crop_window(mask)
    assert window == Window(575 - 132, 310 - 132, 264.0)
    truth = np.array([[530.2, 250.6], [610.0, 400.3]])
    heat_uv = window.from_full(truth, settings.heatmap_size)
    model = TrainedModel("cup", ("a", "b"), settings, 0, _GaussianAt(heat_uv, settings.heatmap_size))
    found = detect(model, view)
    assert np.abs(found.uv - truth).max() < 0.5
    assert found.names == ("a", "b") and found.confidence.shape == (2,)


def test_an_empty_mask_is_a_perception_error():
    model = TrainedModel("cup", ("a",), TINY, 0, _GaussianAt(np.zeros((1, 2)), TINY.heatmap_size))
    with pytest.raises(PerceptionError, match="empty mask"):
        detect(model, _view(np.zeros((D415.height, D415.width), dtype=bool)))
