"""Identification under the board's inventory (``perceiving.assign_classes``): pure logic."""

from __future__ import annotations

from collections import Counter

import pytest


def test_two_segments_taken_for_the_same_class_are_told_apart_by_the_inventory(tooltidy):
    assign = tooltidy.perception.perceiving.assign_classes
    probabilities = [{"brush": 0.90, "hammer": 0.08, "spoon": 0.02},
                     {"brush": 0.60, "hammer": 0.30, "spoon": 0.10}]
    classes = assign(probabilities, Counter({"brush": 1, "hammer": 1}))
    assert [c for c, _ in classes] == ["brush", "hammer"]
    assert classes[0][1] == pytest.approx(0.90 / 0.98)
    assert classes[1][1] == pytest.approx(0.30 / 0.90)


def test_the_matching_maximises_the_joint_probability_not_each_segment_greedily(tooltidy):
    # greedy (the surest segment first) gives brush to segment 0 and leaves segment 1 a hammer at 0.01
    probabilities = [{"brush": 0.50, "hammer": 0.50}, {"brush": 0.99, "hammer": 0.01}]
    classes = tooltidy.perception.perceiving.assign_classes(probabilities, Counter({"brush": 1, "hammer": 1}))
    assert [c for c, _ in classes] == ["hammer", "brush"]


def test_a_class_the_inventory_has_twice_takes_two_segments(tooltidy):
    probabilities = [{"spoon": 0.7, "cup": 0.3}, {"spoon": 0.8, "cup": 0.2}, {"spoon": 0.1, "cup": 0.9}]
    classes = tooltidy.perception.perceiving.assign_classes(probabilities, Counter({"spoon": 2, "cup": 1}))
    assert [c for c, _ in classes] == ["spoon", "spoon", "cup"]


def test_segments_beyond_the_inventory_keep_their_most_probable_class_as_uncertain(tooltidy):
    probabilities = [{"brush": 0.95, "cup": 0.05}, {"brush": 0.90, "cup": 0.10}]
    classes = tooltidy.perception.perceiving.assign_classes(probabilities, Counter({"brush": 1}))
    assert classes[0] == ("brush", pytest.approx(1.0))
    assert classes[1] == ("brush", pytest.approx(0.45))
    assigned = tooltidy.perception.perceiving.assign_classes(probabilities[:1], Counter())
    assert assigned == [("brush", pytest.approx(0.475))]
