"""Grasping benchmark: thesis Table 2 in simulation, plus the transfer and hammer cases.

    .venv/bin/python bench/grasping.py [--trials N] [--instances M] [--classes C ...] [--json]
                                       [--workers N] [--address ADDR]    (trials on Ray)

For every class of Table 2 (brush, cup, dustpan, screwdriver, spoon), M held-out
instances (1000..) and N trials each (a new pose, camera placement and noise per
trial) the object is scanned once; each of the three models (baseline P1+P2,
handover, tool use) plans a Panda grasp on the scan, which is executed in pybullet
(approach 10 cm, close, lift 10 cm, hold 10 s). Stability is the share of grasps
held; suitability of a task is the share of stable grasps whose fingers touch the
task's region of the true mesh. Transfer: the screwdriver's tool-use model on brushes
and dustpans. Hammer: stability of the three models (thesis Fig. 19).
``seconds_per_grasp`` is the mean planning time (task scores, Algorithm 1 and
refinement; not the scan or the lift). Missing keypoint models are trained first.
Targets: task_suitability >= 0.90; task_stability >= baseline_stability - 0.05;
task_suitability well above baseline_task_suitability; seconds_per_grasp <= 2.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from joinery.errors import PerceptionError
from joinery.executive.cluster import ClusterOptions, add_arguments, options_from, run_calls
from joinery.perception.grasping.hand import Hand
from joinery.perception.grasping.planner import BASELINE
from joinery.perception.grasping.regions import TASKS
from joinery.perception.grasping.trial import run_trial
from joinery.perception.keypoints.data import held_out_indices
from joinery.perception.keypoints.training import load_or_train
from joinery.perception.objects import make_instance
from joinery.perception.scan import scan

TABLE_CLASSES = ("brush", "cup", "dustpan", "screwdriver", "spoon")
MODELS = (BASELINE, "handover", "tool_use")
TRANSFER = ("brush", "dustpan")


def _trial(object_class: str, index: int, trial: int, models: tuple[str, ...],
           transfer_from: str | None = None) -> list[dict]:
    """One trial of an instance (a pose, camera placement and noise): the scan, then each model's
    grasp planned on it and lifted; one record per model (it may run in a Ray worker)."""
    hand = Hand.load("panda")
    keypoints = load_or_train(object_class)  # stored by the driver beforehand: here only loaded
    instance = make_instance(object_class, index)
    seed = 1000 * index + trial
    scanned = scan(instance, keypoints, seed=seed)
    records = []
    for model in models:
        start = time.perf_counter()
        try:
            result = run_trial(instance, model, hand, keypoints, seed, transfer_from=transfer_from, scanned=scanned)
        except PerceptionError as error:  # no valid grasp: a failed trial
            took = time.perf_counter() - start
            records.append({"class": object_class, "instance": index, "trial": trial, "model": model,
                            "stable": False, "reason": f"not planned ({error})",
                            "suits": {t: False for t in TASKS[object_class]}, "plan_s": took, "trial_s": took})
            continue
        records.append({"class": object_class, "instance": index, "trial": trial, "model": model,
                        "stable": result.stable, "reason": result.lift.reason, "suits": result.suits,
                        "plan_s": result.plan.seconds, "trial_s": time.perf_counter() - start})
    return records


def _show(records: list[dict]) -> None:
    first = records[0]
    print(f"{first['class']} {first['instance']} trial {first['trial']}: "
          + ", ".join(f"{r['model']} {r['reason']}" for r in records), file=sys.stderr, flush=True)


def _all_trials(groups: dict[str, tuple[str, tuple[str, ...], str | None]], instances: int, trials: int,
                cluster: ClusterOptions | None) -> dict[str, list[dict]]:
    """Every trial of each group (name: class, models, transfer source) as records, per group."""
    for object_class in sorted({c for c, _, _ in groups.values()}):
        load_or_train(object_class)  # train what is missing once, here, before any worker loads it
    calls = [(c, index, trial, models, transfer) for c, models, transfer in groups.values()
             for index in held_out_indices(instances) for trial in range(trials)]
    results = run_calls(_trial, calls, cluster, on_result=lambda index, records: _show(records))
    per_group = instances * trials
    return {name: [r for records in results[i * per_group:(i + 1) * per_group] for r in records]
            for i, name in enumerate(groups)}


def _share(values: list[bool]) -> float | None:
    return sum(values) / len(values) if values else None


def _rates(records: list[dict], model: str) -> dict:
    mine = [r for r in records if r["model"] == model]
    stable = [r for r in mine if r["stable"]]
    return {"stability": _share([r["stable"] for r in mine]),
            **{task: _share([r["suits"][task] for r in stable]) for task in ("handover", "tool_use")}}


def _mean(values: list[float | None]) -> float:
    present = [v for v in values if v is not None]
    return sum(present) / len(present) if present else 0.0


def _cell(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10, help="trials (poses) per instance (default 10)")
    parser.add_argument("--instances", type=int, default=3, help="held-out instances per class (default 3)")
    parser.add_argument("--classes", nargs="+", default=list(TABLE_CLASSES), choices=TABLE_CLASSES)
    parser.add_argument("--json", action="store_true", help="print one JSON object with the headline figures")
    add_arguments(parser, "one trial after another in this process")
    args = parser.parse_args(argv)
    groups = {**{c: (c, MODELS, None) for c in args.classes},
              **{f"transfer {c}": (c, ("tool_use",), "screwdriver") for c in TRANSFER},
              "hammer": ("hammer", MODELS, None)}
    records = _all_trials(groups, args.instances, args.trials, options_from(args))
    table = {c: records[c] for c in args.classes}
    transfer = {c: records[f"transfer {c}"] for c in TRANSFER}
    hammer = records["hammer"]
    rates = {c: {m: _rates(records, m) for m in MODELS} for c, records in table.items()}
    own = [(c, t) for c in rates for t in ("handover", "tool_use") if t in TASKS[c]]
    everything = [r for records in (*table.values(), *transfer.values(), hammer) for r in records]
    headline = {
        "baseline_stability": _mean([rates[c][BASELINE]["stability"] for c in rates]),
        "task_stability": _mean([rates[c][t]["stability"] for c, t in own]),
        "task_suitability": _mean([rates[c][t][t] for c, t in own]),
        "baseline_task_suitability": _mean([rates[c][BASELINE][t] for c, t in own]),
        "transfer_suitability": _mean([_rates(records, "tool_use")["tool_use"] for records in transfer.values()]),
        "seconds_per_grasp": statistics.mean(r["plan_s"] for r in everything),
    }
    if args.json:
        print(json.dumps(headline))
        return 0
    print(f"Table 2 in simulation: {args.instances} held-out instances x {args.trials} trials per class and model, "
          "Panda hand; stability, then the share of stable grasps suiting each task")
    header = ["class"] + [f"{m} {column}" for m in MODELS for column in ("stab", "hand", "tool")]
    rows = [[c] + [_cell(rates[c][m][k]) for m in MODELS for k in ("stability", "handover", "tool_use")]
            for c in rates]
    widths = [max(len(str(row[i])) for row in [header] + rows) for i in range(len(header))]
    for row in [header] + rows:
        print("  ".join(str(cell).rjust(w) for cell, w in zip(row, widths, strict=True)))
    for c, records in transfer.items():
        r = _rates(records, "tool_use")
        print(f"transfer screwdriver tool_use -> {c}: stability {_cell(r['stability'])}, "
              f"tool use {_cell(r['tool_use'])}")
    for m in MODELS:
        print(f"hammer {m}: stability {_cell(_rates(hammer, m)['stability'])}")
    reasons: dict[str, int] = {}
    for r in everything:
        reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    print("lift outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])))
    plan = [r["plan_s"] for r in everything]
    print(f"planning s per grasp: mean {statistics.mean(plan):.2f}, median {statistics.median(plan):.2f}, "
          f"max {max(plan):.2f}; whole trial (plan + lift) median "
          f"{statistics.median(r['trial_s'] for r in everything):.2f} s over {len(everything)} grasps\n")
    print(json.dumps(headline))
    return 0


if __name__ == "__main__":
    sys.exit(main())
