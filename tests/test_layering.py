"""The layering holds: import-linter's contracts (pyproject.toml) pass, and break on a planted cycle;
the top-level folders are importable only as joinery's subpackages."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from tests.conftest import REPO

LINT = Path(sys.executable).with_name("lint-imports")
FOLDERS = ("planners", "skills", "domains", "executive", "perception", "trees")


def lint(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(LINT), "--no-cache"], cwd=root, capture_output=True, text=True, timeout=300)


def test_the_import_contracts_hold():
    run = lint(REPO)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Contracts: 3 kept, 0 broken." in run.stdout


def test_a_planted_cycle_a_domain_imported_by_the_core_and_a_bare_import_break_them(tmp_path):
    for name in ("pyproject.toml", "joinery", *FOLDERS):
        source = REPO / name
        if source.is_dir() and not source.is_symlink():
            shutil.copytree(source, tmp_path / name, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy(source, tmp_path / name, follow_symlinks=False)
    result = tmp_path / "planners" / "result.py"
    result.write_text(result.read_text() + "\nfrom joinery.executive import cli  # noqa: E402\n")
    (tmp_path / "perception" / "planted.py").write_text("from joinery.domains.beams import plugin  # noqa: F401\n")
    (tmp_path / "executive" / "bare.py").write_text("import planners.result  # noqa: F401\n")
    run = lint(tmp_path)
    assert run.returncode == 1
    assert "No cycles between sibling packages or modules BROKEN" in run.stdout
    assert ".planners -> .executive" in run.stdout or ".executive -> .planners" in run.stdout
    assert "joinery.perception is not allowed to import joinery.domains.beams" in run.stdout
    assert "joinery.perception.planted -> joinery.domains.beams.plugin" in run.stdout
    assert "joinery is not allowed to import planners" in run.stdout


def test_a_folder_imported_by_its_bare_name_is_refused():
    for folder in FOLDERS:
        run = subprocess.run([sys.executable, "-c", f"import {folder}"], cwd=REPO, capture_output=True, text=True,
                             timeout=60)
        assert run.returncode == 1
        assert f"ImportError: {folder} is part of Joinery: import joinery.{folder}, not {folder}" in run.stderr
