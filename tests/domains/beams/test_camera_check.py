"""The cameras' coverage check belongs to runs that observe by camera: ``joinery plan`` observes
nothing and plans what the cameras of the cell could not cover."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from joinery.domains.beams.model.ladder import write_ladder
from joinery.executive.cli import main


@pytest.fixture(scope="module")
def ladder_16(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str]:
    """Sixteen rungs: beyond the cell cameras' views (r13 to r16 and rb start outside them)."""
    assembly, beams = write_ladder(16, tmp_path_factory.mktemp("ladder"))
    return str(assembly), str(beams)


@pytest.mark.slow
def test_plan_plans_a_ladder_the_cameras_do_not_cover(capsys, ladder_16):
    code = main(["plan", ladder_16[0], "--beams", ladder_16[1], "--json"])
    captured = capsys.readouterr()
    assert (code, json.loads(captured.out)["status"]) == (0, "solved"), captured.err
    assert "camera" not in captured.err


def test_the_readme_plan_runs_no_camera_check(data):
    """The README's command plans without the cameras' check (its module never loads)."""
    script = textwrap.dedent(f"""
        import sys
        from joinery.executive.cli import main
        code = main(["plan", {str(data / "d4.xml")!r}, "--beams", {str(data / "ramp_beams.xml")!r}, "--json"])
        print(code, "joinery.domains.beams.perception.camera" in sys.modules)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.stdout.split()[-2:] == ["0", "False"], done.stderr


def test_a_camera_run_of_a_ladder_the_cameras_do_not_cover_is_refused(capsys, tmp_path, ladder_16):
    """Before the world or the record: exit 2 naming the task file and its key cameras."""
    task = tmp_path / "ladder.yaml"
    task.write_text(f"assembly: {ladder_16[0]}\nbeams: {ladder_16[1]}\n")
    out = tmp_path / "out"
    code = main(["run", str(task), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert str(task) in err
    assert "key cameras: r16 at in_r16 is outside every camera's view" in err
    assert not out.exists()
    truth = tmp_path / "truth.yaml"
    truth.write_text(task.read_text() + "observation: ground_truth\n")
    assert main(["tree", str(truth)]) == 0  # the same ladder read by the truth loads
