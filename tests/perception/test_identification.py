"""Identification of a tool's class from its measured points: a small identifier trained in the
test (2 training instances per class, 2 poses each: about 15 s), determinism by seed, refused
model files, held-out instances, and a segment of a rendered two-tool scene."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from joinery.errors import ConfigError
from joinery.perception import identification
from joinery.perception.identification import Identifier, IdentifierSettings, describe, observe
from joinery.perception.objects import OBJECT_CLASSES, make_instance
from joinery.perception.segmentation import match_segments, segment_table_top
from tests.perception.helpers import rotation_about
from tests.perception.test_segmentation import _cloud, _scene

SMALL = IdentifierSettings(instances=2, placements=2, steps=300)


@pytest.fixture(scope="module")
def small() -> Identifier:
    return identification.train(SMALL, seed=0)


def test_the_descriptor_does_not_depend_on_the_pose_on_the_table():
    points = make_instance("hammer", 1000).mesh.vertices
    points = points[points[:, 2] > 0.003]
    moved = points @ rotation_about(np.array([0.0, 0.0, 1.0]), 2.1).T + np.array([0.3, -0.2, 0.0])
    assert np.allclose(describe(points), describe(moved), rtol=0.05, atol=0.1)  # up to the 2 mm voxel grid
    lifted = moved + np.array([0.0, 0.0, 0.7])
    assert np.allclose(describe(lifted, offset=-0.7), describe(moved), rtol=0.05, atol=0.1)  # table at z = 0.7


def test_the_same_seed_trains_the_same_identifier():
    tiny = IdentifierSettings(instances=0, placements=1, steps=20)
    once, again, other = (identification.train(tiny, seed) for seed in (3, 3, 4))
    assert np.array_equal(once.mean, again.mean) and not np.array_equal(once.mean, other.mean)
    for a, b in zip(once.network.state_dict().values(), again.network.state_dict().values(), strict=True):
        assert torch.equal(a, b)


def test_a_saved_identifier_loads_and_a_bad_file_is_refused_naming_it(small, tmp_path):
    path = identification.model_path(SMALL, 0, tmp_path)
    small.save(path)
    loaded = identification.load_or_train(SMALL, 0, tmp_path)  # found, not trained again
    cloud = observe(make_instance("cup", 1000), np.random.default_rng(3))
    assert loaded.identify(cloud).probabilities == small.identify(cloud).probabilities
    path.write_text("not a model")
    with pytest.raises(ConfigError, match=str(path)):
        identification.load_or_train(SMALL, 0, tmp_path)
    small.save(path)
    content = torch.load(path, weights_only=True)
    content["state"] = {name: value[:1] for name, value in content["state"].items()}
    content["mean"] = torch.full((identification.FEATURES,), float("nan"))
    torch.save(content, path)
    with pytest.raises(ConfigError, match="key state") as error:
        Identifier.load(path)
    assert str(path) in str(error.value) and "key mean" in str(error.value)


def test_held_out_instances_are_mostly_identified(small):
    result = identification.evaluate(small, instances=2, placements=1, seed=5)
    assert result.confusion.sum() == 2 * len(OBJECT_CLASSES)
    assert result.accuracy >= 0.75  # this tiny identifier (2 training instances per class)


def test_identifying_the_segments_of_a_two_tool_scene(small):
    scene, owner = _scene([("hammer", 0.3, (-0.02, -0.09)), ("cup", 0.0, (0.03, 0.09))])
    cloud, sigma, label = _cloud(scene, owner)
    result = segment_table_top(cloud, sigma=sigma)
    hammer, cup = (result.segments[m.segment] for m in match_segments(result.segments, [
        np.flatnonzero(label == k) for k in range(2)]) if m.segment is not None)
    for segment, expected in ((hammer, "hammer"), (cup, "cup")):
        found = small.identify(segment, result.plane.normal, result.plane.offset)
        assert found.object_class == expected and found.probability == max(found.probabilities.values())
        assert sum(found.probabilities.values()) == pytest.approx(1.0)
