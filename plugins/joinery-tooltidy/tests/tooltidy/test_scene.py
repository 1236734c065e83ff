"""The Tool Tidy scene: held-out instances, seeded non-overlapping poses, pockets that fit."""

from __future__ import annotations

import numpy as np
import pytest

from joinery.perception.keypoints.data import HELD_OUT_START

from .test_settings import _read, _section


@pytest.fixture(params=["tidy_4", "handover_2", "mixed_5"])
def settings(request, tooltidy):
    return _read(tooltidy, _section(request.param))


def test_instances_are_held_out(tooltidy, settings):
    tools = tooltidy.scene.tools(settings)
    assert [t.object_class for t in tools] == list(settings.tools)
    assert all(t.instance >= HELD_OUT_START for t in tools)
    assert len({t.name for t in tools}) == len(tools)


def test_same_seed_same_scene_other_seed_other_poses(tooltidy, settings):
    a, b, c = (tooltidy.scene.layout(settings, s) for s in (3, 3, 4))
    assert a.poses == b.poses and a.poses != c.poses
    assert [p.rest for p in a.pockets] == [p.rest for p in c.pockets]  # the board does not depend on the seed


@pytest.mark.parametrize("seed", range(5))
def test_tools_lie_apart_on_the_workbench(tooltidy, settings, seed):
    scene = tooltidy.scene.layout(settings, seed)
    geometry = tooltidy.geometry
    outlines = [scene.outline_at(t, p) for t, p in zip(scene.tools, scene.poses, strict=True)]
    for i, a in enumerate(outlines):
        assert geometry.inside_rectangle(a, settings.workbench.centre, settings.workbench.size)
        for b in outlines[i + 1:]:
            assert geometry.gap(a, b) >= tooltidy.scene.TOOL_GAP - 1e-9


def test_pockets_fit_their_tools_and_do_not_overlap(tooltidy, settings):
    scene = tooltidy.scene.layout(settings, 0)
    geometry = tooltidy.geometry
    for tool, pocket in zip(scene.tools, scene.pockets, strict=True):
        assert pocket.tool == tool.name
        clearance = tooltidy.scene.fits(tool, pocket)
        assert settings.clearance * 0.99 <= clearance <= settings.clearance * 1.5
        assert geometry.inside_rectangle(pocket.outline, settings.board.centre, settings.board.size)
    for i, a in enumerate(scene.pockets):
        for b in scene.pockets[i + 1:]:
            assert geometry.gap(a.outline, b.outline) > 0


def test_geometry_gap_and_inside(tooltidy):
    g = tooltidy.geometry
    square = g.convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4 and g.area(square) == pytest.approx(1.0)
    assert g.gap(square, g.placed(square, 3.0, 0.0, 0.0)) == pytest.approx(2.0)
    assert g.gap(square, g.placed(square, 0.5, 0.5, 0.3)) < 0
    assert g.clearance_inside(square, g.grown(square, 0.1)) == pytest.approx(0.1, abs=1e-9)
