"""Generated ladders: valid RAMP XML that loads and closes for any number of rungs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joinery.domains.beams.model.assembly import FitKind
from joinery.domains.beams.model.geometry import solve_geometry
from joinery.domains.beams.model.ladder import PITCH_MM, RUNG_LINK_MM, ladder_xml, write_ladder
from joinery.domains.beams.model.xml_io import load_assembly, load_beamset

RUNG_SPAN_MM = 8.6 + RUNG_LINK_MM + 8.6  # in-m-end at both ends


@pytest.mark.parametrize("rungs", [2, 5, 16])
def test_ladder_loads_and_closes(tmp_path, rungs):
    assembly_path, beam_path = write_ladder(rungs, tmp_path / "out")
    assert (assembly_path.name, beam_path.name) == (f"ladder_{rungs}.xml", f"ladder_{rungs}_beams.xml")
    assert (beam_path.read_text(), assembly_path.read_text()) == ladder_xml(rungs)
    beamset = load_beamset(beam_path)
    assert beamset.warnings == ()
    assembly = load_assembly(assembly_path, beamset)
    assert len(assembly.components) == rungs + 2
    assert len(assembly.connections) == len(set(assembly.pegs)) == 2 * rungs
    assert assembly.base == "ra" and assembly.flipped == frozenset({"rb"})
    assert all(c.kind is FitKind.INTO and c.female_beam in ("ra", "rb") for c in assembly.connections)
    # rail holes one pitch apart
    rail = [j.position_mm for j in beamset.by_name["ra"].joints]
    assert rail == pytest.approx([k * PITCH_MM for k in range(rungs)], abs=1e-6)

    geometry = solve_geometry(assembly)
    for c in assembly.connections:
        poses = geometry.joint_poses
        gap = np.linalg.norm(poses[c.male_joint].position - poses[c.female_joint].position)
        assert gap < 1e-3, c.name
    rb = geometry.placements["rb"]
    assert (*rb.origin_mm, rb.theta, rb.z_sign) == pytest.approx((0.0, RUNG_SPAN_MM, 0.0, -1), abs=1e-6)
    for k in range(1, rungs + 1):
        rung = geometry.placements[f"r{k}"]
        assert (*rung.origin_mm, rung.theta) == pytest.approx(((k - 1) * PITCH_MM, 0.0, math.pi / 2), abs=1e-6)


@pytest.mark.parametrize("rungs", [1, 0, -3])
def test_ladder_needs_two_rungs(rungs):
    with pytest.raises(ValueError, match="at least 2 rungs"):
        ladder_xml(rungs)
