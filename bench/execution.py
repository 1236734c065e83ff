"""Execution benchmark: every shipped task built in simulation, and seeded D1 runs with faults.

    .venv/bin/python bench/execution.py [--quick] [--seeds N] [--json]

Prints the main job (D1 with its GIF, as ``./install.sh`` runs it), then completion,
wall and simulated time, the real-time factor and replans per task (headless), then
the share of seeded D1 runs with fasten failures (p = 0.3) that still complete.
Targets: every task completes; >= 95 % of the faulty runs complete; the main job runs
at least 5x faster than real time with its GIF (its wall time includes rendering and
writing the GIF).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from dataclasses import replace
from pathlib import Path

from joinery.executive.config import load_task
from joinery.executive.run import run_task

REPO = Path(__file__).resolve().parent.parent
TASKS = REPO / "domains" / "beams" / "data" / "tasks"
QUICK = ("d1", "easy_1", "medium_1", "hard_2")


def _run(task: Path, out: Path, seed: int = 0, faults: dict[str, float] | None = None, gif: bool = False) -> dict:
    config = load_task(task)
    config = replace(config, output=out, seed=seed, simulation=replace(config.simulation, gif=gif),
                     **({"faults": faults} if faults is not None else {}))
    summary = run_task(config).as_dict()
    summary["task"] = task.stem
    summary["realtime_factor"] = summary["sim_seconds"] / max(summary["wall_seconds"], 1e-9)
    return summary


def _table(rows: list[dict], columns: list[tuple[str, str]]) -> str:
    cells = [[h for h, _ in columns]] + [[r[k] if isinstance(r[k], str) else
                                          (f"{r[k]:.2f}" if isinstance(r[k], float) else str(r[k])) for _, k in columns]
                                         for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(columns))]
    return "\n".join("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="four tasks and 5 seeds")
    parser.add_argument("--seeds", type=int, default=20, help="seeded D1 runs with faults (default 20)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    seeds = 5 if args.quick else args.seeds
    tasks = [TASKS / f"{t}.yaml" for t in QUICK] if args.quick else sorted(TASKS.glob("*.yaml"))
    with tempfile.TemporaryDirectory() as scratch:
        main_job = _run(TASKS / "d1.yaml", Path(scratch) / "main", gif=True)
        shipped = [_run(t, Path(scratch) / t.stem) for t in tasks]
        faulty = [_run(TASKS / "d1.yaml", Path(scratch) / f"faulty_{s}", seed=s, faults={"fasten": 0.3})
                  for s in range(seeds)]
    completed = sum(1 for r in faulty if r["status"] == "complete")
    report = {
        "main_job": main_job,
        "tasks": shipped,
        "faulty_d1": faulty,
        "faulty_complete_fraction": completed / len(faulty),
        "median_realtime_factor": statistics.median(r["realtime_factor"] for r in shipped + faulty),
    }
    if args.json:
        print(json.dumps(report, indent=2))
        return
    columns = [("task", "task"), ("status", "status"), ("completion", "completion"), ("actions", "actions_executed"),
               ("replans", "replans"), ("sim s", "sim_seconds"), ("wall s", "wall_seconds"),
               ("x real time", "realtime_factor")]
    print("The main job: D1 with its GIF")
    print(_table([main_job], columns))
    print()
    print("Every shipped task, headless, seed 0")
    print(_table(shipped, columns))
    print()
    print(f"D1 with fasten failures (p = 0.3), seeds 0..{seeds - 1}")
    print(_table(faulty, [("seed", "seed"), *columns[1:]]))
    print()
    print(f"faulty runs complete: {completed}/{len(faulty)} ({100 * completed / len(faulty):.0f} %); "
          f"median replans {statistics.median(r['replans'] for r in faulty):.0f}; "
          f"median real-time factor {report['median_realtime_factor']:.1f}x")


if __name__ == "__main__":
    main()
