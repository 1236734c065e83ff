"""Hand-made inputs shared by the planner and executive tests, and a cached planner run."""

from __future__ import annotations

import functools
from pathlib import Path

from joinery.domains.beams.planning.task import BeamTask
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import PlanResult

UNSOLVABLE_BEAMS = """<?xml version="1.0"?>
<!-- Four beams whose geometry closes but that no sequence can assemble. -->
<data>
  <beam name="base">
    <joint name="basej1" part="in-m-end"><child link="basel1"/></joint>
    <link name="basel1" length="120"><parent joint="basej1"/><child joint="basej2"/></link>
    <joint name="basej2" part="in-f"><parent link="basel1"/><child link="basel2"/></joint>
    <link name="basel2" length="120"><parent joint="basej2"/><child joint="basej3"/></link>
    <joint name="basej3" part="in-m-end"><parent link="basel2"/></joint>
  </beam>
  <beam name="m">
    <joint name="mj1" part="in-m-end"><child link="ml1"/></joint>
    <link name="ml1" length="120"><parent joint="mj1"/><child joint="mj2"/></link>
    <joint name="mj2" part="thru-m"><parent link="ml1"/><child link="ml2"/></joint>
    <link name="ml2" length="120"><parent joint="mj2"/><child joint="mj3"/></link>
    <joint name="mj3" part="in-m-end"><parent link="ml2"/></joint>
  </beam>
  <beam name="g">
    <joint name="gj1" part="in-m-end"><child link="gl1"/></joint>
    <link name="gl1" length="100"><parent joint="gj1"/><child joint="gj2"/></link>
    <joint name="gj2" part="in-f"><parent link="gl1"/><child link="gl2"/></joint>
    <link name="gl2" length="95.6"><parent joint="gj2"/><child joint="gj3"/></link>
    <joint name="gj3" part="angle-f"><parent link="gl2"/><child link="gl3"/></joint>
    <link name="gl3" length="50"><parent joint="gj3"/><child joint="gj4"/></link>
    <joint name="gj4" part="in-m-end"><parent link="gl3"/></joint>
  </beam>
  <beam name="f">
    <joint name="fj1" part="in-m-end"><child link="fl1"/></joint>
    <link name="fl1" length="165.16"><parent joint="fj1"/><child joint="fj2"/></link>
    <joint name="fj2" part="angle-f"><parent link="fl1"/><child link="fl2"/></joint>
    <link name="fl2" length="50"><parent joint="fj2"/><child joint="fj3"/></link>
    <joint name="fj3" part="in-m-end"><parent link="fl2"/></joint>
  </beam>
</data>
"""

UNSOLVABLE_ASSEMBLY = """<?xml version="1.0"?>
<!-- m stands square on the base and is capped by g; m passes through the diagonal f,
     whose end goes into g. So f must come before m (m passes through it), g after m
     (g caps m) and f after g (f is held only by g): no sequence places f. -->
<assembly>
  <component beam="base" base="True"/>
  <component beam="m"/>
  <component beam="f"/>
  <component beam="g"/>
  <connection name="C1"><element component="m" joint="mj1"/><element component="base" joint="basej2"/></connection>
  <connection name="C2"><element component="m" joint="mj3"/><element component="g" joint="gj2"/></connection>
  <connection name="C3"><element component="m" joint="mj2"/><element component="f" joint="fj2"/></connection>
  <connection name="C4"><element component="f" joint="fj1"/><element component="g" joint="gj3"/></connection>
</assembly>
"""


def write_unsolvable(directory: Path) -> tuple[Path, Path]:
    """Write the unsolvable assembly and its beam set; return (assembly, beam set) paths."""
    assembly, beams = directory / "cycle.xml", directory / "cycle_beams.xml"
    assembly.write_text(UNSOLVABLE_ASSEMBLY)
    beams.write_text(UNSOLVABLE_BEAMS)
    return assembly, beams


@functools.cache
def planned(assembly: str, beamset: str, layers: int = 3, prune: bool = True) -> tuple[BeamTask, PlanResult]:
    """Load and plan once per process (tests only read the frozen results)."""
    task = BeamTask.load(assembly, beamset)
    return task, plan_task(task, PlanOptions(layers=layers, prune=prune))
