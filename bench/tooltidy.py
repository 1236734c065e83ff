"""Tool Tidy benchmark: whole seeded tasks through the executive, judged by the simulation's truth.

    .venv/bin/python bench/tooltidy.py [--scenes N] [--first K] [--json] [--runs FILE] [--from FILE ...]
                                       [--workers N] [--address ADDR]    (scenes on Ray)

Six sets of N seeded scenes (default 20): four tools stowed (``tidy_4``) and two handed
over (``handover_2``), each with the task-oriented grasps, with the baseline grasp (no task
model) and with faults (the tool drops out of the hand as a carry starts, p = 0.2 per
pick-up). A scene's seed lays the tools out; its held-out instances cycle through five
instance sets. Every figure is judged by the run's audit (the simulation's truth), not by
what the robot believed:

- ``stowed_fraction``, ``handover_fraction``: requests met in truth (task grasps);
- ``identification_accuracy``: perceived classes against the true tool nearest where seen;
- ``grasp_success``: pick-ups that lifted the tool on the first candidate and carried it
  to its stow or handover (a pick-up that turned a tool over from its side, ``turning``,
  carried nothing: ``turn_overs`` counts those, in every set);
- ``task_suitable_fraction``: of the grasps carried to their purpose, those that suited it
  (stow: the fingers never touched the board and the tool hung level within 10 degrees;
  handover: the person's grip on the handle);
- ``baseline_handover_fraction``: handovers met in truth with the baseline grasp; since a
  grasp that covers the handle is put back and grasped again, the baseline gets there too,
  later: ``handover_grasp_suited_fraction`` and ``baseline_handover_grasp_suited_fraction``
  compare the grasps presented to the person (held by the handle), the thesis's H1 per grasp
  within whole tasks;
- ``faulty_complete_fraction`` (every request met in truth);
  ``replans_median`` (faulty runs); ``sim_seconds_per_tool``, ``wall_seconds_per_tool``
  (task-grasp runs, per requested tool).

Targets: stowed >= 0.90, handover >= 0.90, identification >= 0.95, task-suitable >= 0.90,
the baseline's handover fraction clearly lower, >= 0.90 of faulty scenes complete.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from joinery.executive.cluster import add_arguments, options_from, run_calls
from joinery.executive.config import load_task
from joinery.executive.record import read_events
from joinery.executive.run import run_task

REPO = Path(__file__).resolve().parent.parent
TASKS = REPO / "plugins" / "joinery-tooltidy" / "tasks"
INSTANCE_SETS = 5
DROP = {"pick_up_for_f": 0.2}
SETS = tuple((task, grasping, faults) for task in ("tidy_4", "handover_2")
             for grasping, faults in (("task", None), ("baseline", None), ("task", DROP)))
"""(task file, grasping, faults) of the six sets."""
LEVEL = math.radians(10.0)
SUITED_HANDLE = 0.8


def _scene(task: str, seed: int, grasping: str = "task", faults: dict[str, float] | None = None) -> dict[str, Any]:
    """One seeded scene of ``task`` and its grasps, its record in a scratch directory of its own (it
    may run in a Ray worker)."""
    config = load_task(TASKS / f"{task}.yaml")
    settings = replace(config.task, instance_set=seed % INSTANCE_SETS, grasping=grasping)
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "run"
        config = replace(config, task=settings, output=out, seed=seed, faults=faults or {},
                         simulation=replace(config.simulation, gif=False))
        summary = run_task(config).as_dict()
        events = [e for e in read_events(out / "events.jsonl") if e["kind"] == "action_end"]
    summary.setdefault("audit", {"tools_stowed": 0, "handovers_done": 0, "tools": {}, "identified": {}})
    return {"task": task, "seed": seed, "grasping": grasping, "faulty": bool(faults), **summary, **_grasps(events)}


def _show(run: dict[str, Any]) -> None:
    """One line on a run that ended."""
    audit = run["audit"]
    print(f"  {run['task']} seed {run['seed']} {run['grasping']}{' faulty' if run['faulty'] else ''}: "
          f"{run['status']}, truth {audit['tools_stowed']}/{run['tools_total']} stowed, "
          f"{audit['handovers_done']}/{run['handovers_total']} handed, {run['replans']} replans, "
          f"{run['sim_seconds']:.0f} s sim, {run['wall_seconds']:.0f} s wall", file=sys.stderr, flush=True)


def _grasps(ends: list[dict[str, Any]]) -> dict[str, int]:
    """Pick-ups and their fate in one run's action_end events, in order; a pick-up that turned a
    tool over (``turning``) carried nothing and is counted apart."""
    picks = first_try = carried = suited = turned = 0
    holding: dict[str, Any] | None = None
    for event in ends:
        name = event["action"].split("(")[0]
        data = event.get("data", {})
        if name == "pick_up_for_f" and data.get("turned_over"):
            turned += 1
        elif name == "pick_up_for_f":
            picks += 1
            holding = data if event["status"] == "success" else None
        elif name in ("stow_f", "hand_over_f") and holding is not None:
            carried += 1
            first_try += holding.get("tries") == 1
            if name == "stow_f":
                suited += (not data.get("touched_board", True)) and data.get("tilt", math.inf) <= LEVEL
            else:
                suited += data.get("handle_fraction", 0.0) >= SUITED_HANDLE
            holding = None
    return {"pick_ups": picks, "first_try_carried": first_try, "carried": carried, "suited": suited,
            "turn_overs": turned}


def _fraction(done: float, total: float) -> float:
    return done / total if total else math.nan


def _met(run: dict[str, Any]) -> bool:
    audit = run["audit"]
    return audit["tools_stowed"] == run["tools_total"] and audit["handovers_done"] == run["handovers_total"]


def report(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The benchmark's figures from every run's record."""
    task = [r for r in runs if r["grasping"] == "task" and not r["faulty"]]
    stow = [r for r in task if r["task"] == "tidy_4"]
    hand = [r for r in task if r["task"] == "handover_2"]
    baseline_hand = [r for r in runs if r["grasping"] == "baseline" and r["task"] == "handover_2"]
    baseline_stow = [r for r in runs if r["grasping"] == "baseline" and r["task"] == "tidy_4"]
    faulty = [r for r in runs if r["faulty"]]
    identified = [p for r in task for p in r["audit"]["identified"].values()]
    tools = sum(r["tools_total"] + r["handovers_total"] for r in task)
    return {
        "stowed_fraction": _fraction(sum(r["audit"]["tools_stowed"] for r in stow),
                                     sum(r["tools_total"] for r in stow)),
        "handover_fraction": _fraction(sum(r["audit"]["handovers_done"] for r in hand),
                                       sum(r["handovers_total"] for r in hand)),
        "identification_accuracy": _fraction(sum(p["correct"] for p in identified), len(identified)),
        "grasp_success": _fraction(sum(r["first_try_carried"] for r in task), sum(r["pick_ups"] for r in task)),
        "task_suitable_fraction": _fraction(sum(r["suited"] for r in task), sum(r["carried"] for r in task)),
        "baseline_handover_fraction": _fraction(sum(r["audit"]["handovers_done"] for r in baseline_hand),
                                                sum(r["handovers_total"] for r in baseline_hand)),
        "handover_grasp_suited_fraction": _fraction(sum(r["suited"] for r in hand), sum(r["carried"] for r in hand)),
        "baseline_handover_grasp_suited_fraction": _fraction(sum(r["suited"] for r in baseline_hand),
                                                             sum(r["carried"] for r in baseline_hand)),
        "baseline_stowed_fraction": _fraction(sum(r["audit"]["tools_stowed"] for r in baseline_stow),
                                              sum(r["tools_total"] for r in baseline_stow)),
        "faulty_complete_fraction": _fraction(sum(_met(r) for r in faulty), len(faulty)),
        "replans_median": statistics.median(r["replans"] for r in faulty) if faulty else math.nan,
        "sim_seconds_per_tool": _fraction(sum(r["sim_seconds"] for r in task), tools),
        "wall_seconds_per_tool": _fraction(sum(r["wall_seconds"] for r in task), tools),
        "turn_overs": sum(r.get("turn_overs", 0) for r in runs),
        "scenes_per_set": len(stow),
    }


def _table(runs: list[dict[str, Any]]) -> str:
    rows = [("set", "scenes", "complete (truth)", "stowed", "handed", "turn-overs", "replans (median)", "sim s/run",
             "wall s/run")]
    for label, task, grasping, faulty in (("stow, task grasps", "tidy_4", "task", False),
                                          ("stow, baseline", "tidy_4", "baseline", False),
                                          ("stow, drops p=0.2", "tidy_4", "task", True),
                                          ("handover, task grasps", "handover_2", "task", False),
                                          ("handover, baseline", "handover_2", "baseline", False),
                                          ("handover, drops p=0.2", "handover_2", "task", True)):
        group = [r for r in runs if r["task"] == task and r["grasping"] == grasping and r["faulty"] == faulty]
        if not group:
            continue
        rows.append((label, str(len(group)), f"{sum(_met(r) for r in group)}/{len(group)}",
                     f"{sum(r['audit']['tools_stowed'] for r in group)}/{sum(r['tools_total'] for r in group)}",
                     f"{sum(r['audit']['handovers_done'] for r in group)}/{sum(r['handovers_total'] for r in group)}",
                     str(sum(r.get("turn_overs", 0) for r in group)),
                     f"{statistics.median(r['replans'] for r in group):.0f}",
                     f"{statistics.median(r['sim_seconds'] for r in group):.1f}",
                     f"{statistics.median(r['wall_seconds'] for r in group):.1f}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20, help="seeded scenes per set (default 20)")
    parser.add_argument("--first", type=int, default=0, help="seed of the first scene (default 0)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (the figures and every run)")
    parser.add_argument("--runs", type=Path, help="append every run's record to this JSON-lines file as it ends")
    parser.add_argument("--from", dest="sources", type=Path, nargs="+",
                        help="report on the runs of such files (runs of one seed and set counted once), run nothing")
    add_arguments(parser, "one scene after another in this process")
    args = parser.parse_args()
    if args.sources:
        read = [json.loads(line) for source in args.sources for line in source.read_text().splitlines() if line]
        runs = list({(r["task"], r["grasping"], r["faulty"], r["seed"]): r for r in read}.values())
    else:
        for task in {task for task, _, _ in SETS}:  # the default models, trained here if missing, before any worker
            load_task(TASKS / f"{task}.yaml").load().prepare()

        def keep(index: int, run: dict[str, Any]) -> None:
            _show(run)
            if args.runs is not None:
                with args.runs.open("a") as log:
                    log.write(json.dumps(run, default=str) + "\n")

        # seed by seed: a partial record covers every set
        calls = [(task, seed, grasping, faults) for seed in range(args.first, args.first + args.scenes)
                 for task, grasping, faults in SETS]
        runs = run_calls(_scene, calls, options_from(args), on_result=keep)
    figures = report(runs)
    if args.json:
        print(json.dumps({**figures, "runs": runs}, indent=2, default=str))
        return
    print(_table(runs))
    print()
    for key, value in figures.items():
        print(f"{key:28s} {value:.3f}" if isinstance(value, float) else f"{key:28s} {value}")


if __name__ == "__main__":
    main()
