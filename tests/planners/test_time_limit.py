"""Time limits are checked as numbers: 0, negative and NaN are bad input, inf is no limit."""

from __future__ import annotations

import json
import math
import time

import pytest

from joinery.domains.beams.model.ladder import write_ladder
from joinery.domains.beams.planning.task import BeamTask
from joinery.executive.cli import main
from joinery.planners.pipeline import PlanOptions, checked_time_limit, plan_task
from tests.planners._instances import planned
from tests.planners.test_cancel import HANG_GUARD_S


def plan(capsys, *argv: str) -> tuple[int, str, str]:
    """``joinery plan`` in-process: exit code (argparse's too), stdout, stderr; never a traceback."""
    try:
        code = main(["plan", *argv])
    except SystemExit as exc:  # argparse refuses a bad option value with exit 2
        code = exc.code if isinstance(exc.code, int) else 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    return code, captured.out, captured.err


@pytest.mark.parametrize("limit", ["0", "-1", "-0.5", "nan", "-inf", "abc", ""])
def test_a_bad_time_limit_is_bad_input_naming_the_option(capsys, data, limit):
    code, out, err = plan(capsys, str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml"),
                          f"--time-limit={limit}", "--json")
    assert code == 2
    assert out == ""
    assert "argument --time-limit" in err and repr(limit) in err


@pytest.mark.parametrize("limit", ["inf", "1e10", "1e300"])
def test_a_huge_or_infinite_time_limit_is_no_limit(capsys, data, limit):
    code, out, _ = plan(capsys, str(data / "d1.xml"), "--beams", str(data / "ramp_beams.xml"),
                        "--time-limit", limit, "--json")
    result = json.loads(out)
    _, reference = planned(str(data / "d1.xml"), str(data / "ramp_beams.xml"))
    assert (code, result["status"]) == (0, "solved")
    assert len(result["fine"]) == len(reference.fine)


@pytest.mark.parametrize(("given", "taken"), [(None, None), (math.inf, None), (2.5, 2.5), (1e300, 1e300)])
def test_checked_time_limit_maps_inf_to_no_limit(given, taken):
    assert checked_time_limit(given) == taken


@pytest.mark.parametrize("limit", [0.0, -1.0, math.nan, -math.inf])
def test_plan_task_refuses_a_bad_time_limit(data, limit):
    task = BeamTask.load(data / "d1.xml", data / "ramp_beams.xml")
    with pytest.raises(ValueError, match="time limit must be more than 0 seconds"):
        plan_task(task, PlanOptions(time_limit=limit))



@pytest.fixture(scope="module")
def ladder_96(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, str]:
    """A ladder whose two-layer coarse problem grounds for minutes in one clingo call."""
    assembly, beams = write_ladder(96, tmp_path_factory.mktemp("ladder"))
    return str(assembly), str(beams)


@pytest.mark.parametrize("layers", ["2", "3"])
def test_a_time_limit_is_kept_in_every_layer_grounding_included(capsys, ladder_96, layers):
    """The limit ends the call in the layer it reaches, a ground call clingo cannot interrupt too."""
    started = time.monotonic()
    code, out, _ = plan(capsys, ladder_96[0], "--beams", ladder_96[1], "--layers", layers, "--time-limit", "2",
                        "--json")
    assert time.monotonic() - started < HANG_GUARD_S  # it ran 34-44 s past a 5 s limit before
    result = json.loads(out)
    assert (code, result["status"]) == (1, "timeout")
    assert "time limit reached" in result["reason"], result["reason"]
