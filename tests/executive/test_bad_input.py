"""Bad input to run, tree, skills and domains: one exit code per meaning, the culprit named,
never a traceback, and an earlier record never lost (one test per class of bad input)."""

from __future__ import annotations

import json
import sys
import types
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import joinery.plugins as plugin_loading
from joinery.executive.cli import EXIT_BAD_INPUT, EXIT_FAILURE, main
from joinery.executive.signals import EXIT_INTERRUPTED
from tests.conftest import DATA

TASKS = DATA / "tasks"


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    return code, captured.out, captured.err


def task_file(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "task.yaml"
    path.write_text(f"assembly: {DATA / 'd1.xml'}\nbeams: {DATA / 'ramp_beams.xml'}\n{body}")
    return path


@pytest.mark.parametrize(("body", "argv", "named"), [
    ("faults: {fastn: 0.5}\n", [], "faults: fastn is not a skill of domain beams"),
    ("", ["--faults", "assemble_f_sqare=0.5"], "faults: assemble_f_sqare is not a skill"),
])
def test_a_fault_for_no_skill_is_bad_input(capsys, tmp_path, body, argv, named):
    code, out, err = run_main(capsys, "run", str(task_file(tmp_path, body)), "--out", str(tmp_path / "run"), *argv)
    assert code == EXIT_BAD_INPUT and named in err and out == ""
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("what", ["file", "foreign directory"])
def test_an_output_that_is_no_run_record_is_refused_and_kept(capsys, tmp_path, what):
    out = tmp_path / "out"
    if what == "file":
        out.write_text("mine")
    else:
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    code, _, err = run_main(capsys, "run", str(task_file(tmp_path, "")), "--out", str(out))
    assert code == EXIT_BAD_INPUT and f"output {out}" in err
    assert (out.read_text() if what == "file" else (out / "notes.txt").read_text()) == "mine"


@pytest.mark.parametrize(("tree", "named"), [
    ("- observe\n- plan\n", "root"),
    ("sequence: {children: 3}\n", "root.sequence.children"),
    ("retry: {attempts: -1, child: {plan: {}}}\n", "root.retry.attempts"),
    ("timeout: {seconds: 0, child: {plan: {}}}\n", "root.timeout.seconds"),
])
def test_a_bad_tree_file_is_named_with_its_node_on_the_console(capsys, tmp_path, tree, named):
    path = tmp_path / "tree.yaml"
    path.write_text(tree)
    task = task_file(tmp_path, f"tree: {path}\n")
    for command in ("tree", "run"):
        code, _, err = run_main(capsys, command, str(task))
        assert code == EXIT_BAD_INPUT and str(path) in err and named in err


def test_plugins_that_fail_are_listed_as_json_and_exit_3(capsys, monkeypatch):
    exits = types.ModuleType("exits_at_import")
    monkeypatch.setitem(sys.modules, "exits_at_import", exits)

    class Exiting(EntryPoint):
        def load(self):
            raise SystemExit(1)

    real = plugin_loading.entry_points
    monkeypatch.setattr(plugin_loading, "entry_points",
                        lambda group: [*real(group=group), Exiting("exits", "exits_at_import", group)])
    for command, kind in (("skills", "skill"), ("domains", "domain")):
        code, out, _ = run_main(capsys, command, "--json")
        data = json.loads(out)
        assert code == EXIT_FAILURE and data[f"{kind}s"]  # the others still load
        (error,) = data["load_errors"]
        assert f"{kind} plugin exits (exits_at_import" in error and "SystemExit" in error


def test_an_internal_error_is_one_line_and_exit_3(capsys, monkeypatch):
    import joinery.executive.tree as tree_module

    def broken(config):
        raise RuntimeError("a bug in the tree builder")

    monkeypatch.setattr(tree_module, "build_tree", broken)
    code, _, err = run_main(capsys, "tree", str(TASKS / "d1.yaml"))
    assert code == EXIT_FAILURE
    assert err.strip() == ("internal error in joinery tree: RuntimeError: a bug in the tree builder "
                           "(run with -v for the traceback)")


def test_ctrl_c_exits_130(capsys, monkeypatch):
    import joinery.executive.tree as tree_module

    def interrupted(config):
        raise KeyboardInterrupt

    monkeypatch.setattr(tree_module, "build_tree", interrupted)
    code, _, err = run_main(capsys, "tree", str(TASKS / "d1.yaml"))
    assert code == EXIT_INTERRUPTED and err.strip() == "interrupted"
