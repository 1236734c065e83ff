"""One import root: a wheel built from the repository installs ``joinery`` and nothing else."""

from __future__ import annotations

import ast
import csv
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.conftest import DATA, REPO

pytestmark = pytest.mark.slow

SOURCES = ("pyproject.toml", "README.md", "joinery", "planners", "skills", "domains", "executive", "perception",
           "trees")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a copy of the sources (the build leaves nothing in the repository)."""
    source = tmp_path_factory.mktemp("source")
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy(path, source / name)
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(out),
                    str(source)], check=True, capture_output=True, timeout=300)
    (built,) = out.glob("joinery-*.whl")
    return built


def test_the_wheel_holds_only_the_joinery_package(wheel):
    with zipfile.ZipFile(wheel) as archive:
        record = next(n for n in archive.namelist() if n.endswith(".dist-info/RECORD"))
        rows = list(csv.reader(archive.read(record).decode().splitlines()))
        entry_points = archive.read(record.replace("RECORD", "entry_points.txt")).decode()
    tops = {row[0].split("/")[0] for row in rows}
    assert tops == {"joinery", record.split("/")[0]}
    names = {row[0] for row in rows}
    for expected in ("joinery/planners/solver.py", "joinery/domains/robot/coarse.lp", "joinery/trees/assembly.yaml",
                     "joinery/domains/beams/data/tasks/d1.yaml", "joinery/perception/grasping/hands/three_finger.urdf",
                     "joinery/domains/beams/planning/coarse.lp", "joinery/domains/beams/planning/coarse.pddl"):
        assert expected in names
    assert "beams = joinery.domains.beams.plugin" in entry_points
    assert "beams = joinery.domains.beams.skills" in entry_points


def test_the_installed_wheel_imports_and_plans(wheel, tmp_path):
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    assert sorted(p.name for p in site.iterdir() if not p.name.endswith(".dist-info")) == ["bin", "joinery"]
    assert [p.name for p in (site / "bin").iterdir()] == ["joinery"]  # the console script
    env = {**os.environ, "PYTHONPATH": str(site)}
    probe = ("import joinery.planners, joinery.executive.cli; from joinery.domains.registry import DomainRegistry; "
             "print(joinery.planners.__file__); print(sorted(DomainRegistry.discover().entries))")
    run = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0].startswith(str(site / "joinery" / "planners"))
    assert "beams" in ast.literal_eval(lines[1])  # the wheel's domain (plugins installed beside it add theirs)
    plan = subprocess.run([sys.executable, "-m", "joinery.executive.cli", "plan", str(DATA / "d1.xml"),
                           "--beams", str(DATA / "ramp_beams.xml"), "--json"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert plan.returncode == 0, plan.stderr
    assert '"status": "solved"' in plan.stdout
