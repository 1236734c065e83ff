"""``joinery run``, ``joinery tree`` and ``joinery skills``: arguments, output and exit codes.

``run`` is tested against a stand-in ``executive.run`` module, so no simulation starts.
"""

from __future__ import annotations

import json
import subprocess
import sys
import types
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import joinery.plugins as plugin_loading
from joinery.executive.cli import main
from joinery.executive.record import Summary
from tests.conftest import DATA

TASKS = DATA / "tasks"


@pytest.fixture
def fake_run(monkeypatch):
    """Replace ``executive.run`` by a module whose ``run_task`` records its call and reports progress."""
    calls = []
    status = {"value": "complete"}

    def run_task(config, progress=lambda text: None):
        calls.append(config)
        progress("planning d1")
        progress("action 1/92 move(rob0, l1)")
        fastened = 4 if status["value"] == "complete" else 2
        return Summary(status=status["value"], completion=fastened / 4, actions_executed=92, replans=1,
                       counts={"connections_fastened": fastened, "connections_total": 4, "beams_placed": 4,
                               "beams_total": 4},
                       failures={"pick": 1}, sim_seconds=300.0, wall_seconds=12.5, seed=config.seed)

    module = types.ModuleType("joinery.executive.run")
    module.run_task = run_task  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "joinery.executive.run", module)
    return calls, status


def test_run_prints_progress_then_the_summary_and_exits_0_when_complete(capsys, fake_run, tmp_path):
    calls, _ = fake_run
    code = main(["run", str(TASKS / "d1.yaml"), "--out", str(tmp_path), "--seed", "5", "--gui",
                 "--faults", "pick=0.2", "fasten=0.1"])
    out = capsys.readouterr().out
    assert code == 0
    lines = out.splitlines()
    assert lines[:2] == ["planning d1", "action 1/92 move(rob0, l1)"]
    assert lines[2] == f"d1: complete, 100% complete; record in {tmp_path}"
    assert "connections_fastened" in out and "failures" in out
    (config,) = calls
    assert (config.output, config.seed, config.simulation.gui) == (tmp_path, 5, True)
    assert dict(config.faults) == {"pick": 0.2, "fasten": 0.1}
    assert config.task.assembly == DATA / "d1.xml"


@pytest.mark.parametrize(("status", "code"), [("incomplete", 1), ("error", 3)])
def test_run_exit_code_follows_the_summary(capsys, fake_run, status, code):
    fake_run[1]["value"] = status
    assert main(["run", str(TASKS / "d1.yaml")]) == code
    assert f"d1: {status}" in capsys.readouterr().out


def test_run_an_assembly_with_a_beam_set_uses_the_defaults(capsys, fake_run):
    calls, _ = fake_run
    assert main(["run", str(DATA / "d2.xml"), "--beams", str(DATA / "ramp_beams.xml")]) == 0
    (config,) = calls
    assert (config.path, config.task.assembly, config.output) == (None, DATA / "d2.xml", Path("runs/d2"))
    assert config.planner.layers == 3 and config.max_replans == 10


def bad_run(capsys, *argv: str) -> str:
    code = main(["run", *argv])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    return captured.err


def test_run_a_bad_task_file_exits_2_naming_the_key_and_the_file(capsys, fake_run, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"assembly: {DATA / 'd1.xml'}\nbeams: {DATA / 'ramp_beams.xml'}\nplaner: {{layers: 2}}\n")
    err = bad_run(capsys, str(bad))
    assert f"error: {bad}" in err
    assert "unknown key planer (did you mean planner?)" in err
    assert fake_run[0] == []


@pytest.mark.parametrize(("argv", "message"), [
    (["d1.xml"], "an assembly file needs --beams"),
    (["tasks/d1.yaml", "--beams", "ramp_beams.xml"], "--beams is for an assembly file"),
    (["d1.txt"], "expected a task file (.yaml) or an assembly file (.xml), found .txt"),
    (["tasks/d1.yaml", "--faults", "pick"], "--faults 'pick': expected SKILL=P"),
    (["tasks/d1.yaml", "--faults", "pick=2"], "--faults pick=2: probability must be between 0 and 1"),
    (["missing.yaml"], "cannot read file"),
])
def test_run_bad_arguments_exit_2(capsys, fake_run, argv, message):
    err = bad_run(capsys, *(str(DATA / a) if a.endswith((".xml", ".yaml", ".txt")) else a for a in argv))
    assert message in err


def test_skills_json_lists_skills_with_plugin_and_distribution(capsys):
    assert main(["skills", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"skills", "load_errors"}
    assert data["load_errors"] == []
    assert all(set(entry) == {"skill", "domain", "plugin", "distribution"} for entry in data["skills"])
    assert {"skill": "fasten", "domain": "beams", "plugin": "beams", "distribution": "joinery"} in data["skills"]
    if _example_installed():
        assert {"skill": "wait", "domain": "*", "plugin": "example",
                "distribution": "joinery-example-skill"} in data["skills"]


def _example_installed() -> bool:
    from importlib.metadata import PackageNotFoundError, distribution

    try:
        distribution("joinery-example-skill")
    except PackageNotFoundError:
        return False
    return True


def test_skills_table_and_broken_plugins(capsys, monkeypatch):
    real = plugin_loading.entry_points
    monkeypatch.setattr(plugin_loading, "entry_points",
                        lambda group: [*real(group=group), EntryPoint("broken", "nonexistent.module", group)])
    assert main(["skills"]) == 3
    captured = capsys.readouterr()
    assert captured.out.splitlines()[0].split() == ["skill", "domain", "plugin", "distribution"]
    assert "error: skill plugin broken (nonexistent.module" in captured.err
    assert captured.err.count("nonexistent.module") == 1  # said once, not logged and printed


def test_domains_json_lists_beams_and_its_distribution(capsys):
    assert main(["domains", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"domain": "beams", "plugin": "beams", "distribution": "joinery"} in data["domains"]
    assert data["load_errors"] == []


def test_a_broken_domain_plugin_is_reported_by_name_and_the_others_still_load(capsys, monkeypatch):
    real = plugin_loading.entry_points
    monkeypatch.setattr(plugin_loading, "entry_points",
                        lambda group: [*real(group=group), EntryPoint("bricks", "no_such_bricks", group)])
    assert main(["domains"]) == 3
    captured = capsys.readouterr()
    assert "beams" in captured.out
    assert "error: domain plugin bricks (no_such_bricks" in captured.err and "failed to import" in captured.err


def test_an_unknown_domain_in_a_task_file_exits_2_naming_it(capsys, fake_run, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("domain: bricks\n")
    err = bad_run(capsys, str(bad))
    assert "key domain: unknown domain 'bricks' (installed: beams" in err


def test_tree_prints_the_tree_of_a_task(capsys):
    pytest.importorskip("joinery.executive.tree")
    assert main(["tree", str(TASKS / "d1.yaml")]) == 0
    out = capsys.readouterr().out
    assert out.strip()
    assert "[-]" not in out  # show_status=False: no marks for the (never ticked, INVALID) behaviours


def test_console_script_skills_json():
    script = Path(sys.executable).with_name("joinery")
    if not script.exists():
        pytest.skip("the joinery console script is not installed in this environment")
    run = subprocess.run([str(script), "skills", "--json"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "skills" in json.loads(run.stdout)
    assert run.stderr == ""  # pybullet's build-time line included


def test_version_is_printed(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == "joinery 0.1.0"


def test_verbosity_may_follow_the_command(capsys):
    assert main(["domains", "--json", "-v"]) == 0
    assert "beams" in capsys.readouterr().out
    import logging

    assert logging.getLogger().level == logging.INFO
    assert main(["-vv", "domains", "--json"]) == 0 and logging.getLogger().level == logging.DEBUG
    assert main(["domains", "--json"]) == 0 and logging.getLogger().level == logging.WARNING


def test_two_domains_with_one_name_are_reported_naming_both_plugins(capsys, monkeypatch):
    import types as module_types

    from joinery.domains.beams.plugin import BeamDomain
    from joinery.hookspecs import hookimpl

    second = module_types.ModuleType("second_beams")
    second.joinery_register_domains = hookimpl(lambda register: register(BeamDomain()))  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "second_beams", second)
    real = plugin_loading.entry_points
    monkeypatch.setattr(plugin_loading, "entry_points",
                        lambda group: [*real(group=group), EntryPoint("zbeams", "second_beams", group)])
    assert main(["domains", "--json"]) == 3
    data = json.loads(capsys.readouterr().out)
    assert {"domain": "beams", "plugin": "beams", "distribution": "joinery"} in data["domains"]
    (error,) = data["load_errors"]
    assert "domain plugin zbeams (second_beams" in error
    assert "two domains named beams: plugin beams (joinery) and plugin zbeams" in error
