"""Execution benchmark: every shipped task built in simulation, and seeded D1 runs with faults.

    .venv/bin/python bench/execution.py [--quick] [--seeds N] [--observation camera|ground_truth] [--json]

Prints the main job (D1 with its GIF, as ``./install.sh`` runs it), then completion,
wall and simulated time, the real-time factor and replans per task (headless), then
the share of seeded D1 runs with fasten failures (p = 0.3) that still complete. With
the camera observer (``--observation camera``) every run also gives its pose estimates' median
errors against the truth (beam position and angle, peg position), and the beams it
saw misaligned (each beam counted once per stretch of observations showing it so).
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


def _run(task: Path, out: Path, observation: str, seed: int = 0, faults: dict[str, float] | None = None,
         gif: bool = False) -> dict:
    config = load_task(task)
    config = replace(config, output=out, seed=seed, simulation=replace(config.simulation, gif=gif),
                     task=replace(config.task, observation=observation),
                     **({"faults": faults} if faults is not None else {}))
    summary = run_task(config).as_dict()
    summary["task"] = task.stem
    summary["realtime_factor"] = summary["sim_seconds"] / max(summary["wall_seconds"], 1e-9)
    estimates = summary.get("audit", {}).get("pose_estimates", {})
    summary["beam_mm"] = estimates.get("beam_position_mm_median", float("nan"))
    summary["beam_deg"] = estimates.get("beam_angle_deg_median", float("nan"))
    summary["peg_mm"] = estimates.get("peg_position_mm_median", float("nan"))
    summary["seen_misaligned"] = _seen_misaligned(out / "events.jsonl")
    return summary


def _seen_misaligned(events: Path) -> int:
    """Beams the observations showed misaligned, each once per stretch of observations showing it so."""
    count, shown = 0, set()
    for line in events.read_text().splitlines():
        event = json.loads(line)
        if event["kind"] == "observation":
            now = set(event.get("misaligned", []))
            count += len(now - shown)
            shown = now
    return count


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
    parser.add_argument("--observation", choices=("camera", "ground_truth"), default="ground_truth",
                        help="how the runs observe the beams and pegs (default ground_truth, the task files')")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    seeds = 5 if args.quick else args.seeds
    tasks = [TASKS / f"{t}.yaml" for t in QUICK] if args.quick else sorted(TASKS.glob("*.yaml"))
    with tempfile.TemporaryDirectory() as scratch:
        seen = args.observation
        main_job = _run(TASKS / "d1.yaml", Path(scratch) / "main", seen, gif=True)
        shipped = [_run(t, Path(scratch) / t.stem, seen) for t in tasks]
        faulty = [_run(TASKS / "d1.yaml", Path(scratch) / f"faulty_{s}", seen, seed=s, faults={"fasten": 0.3})
                  for s in range(seeds)]
    completed = sum(1 for r in faulty if r["status"] == "complete")
    report = {
        "observation": args.observation,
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
               ("x real time", "realtime_factor"), ("beam mm", "beam_mm"), ("beam deg", "beam_deg"),
               ("peg mm", "peg_mm"), ("seen misaligned", "seen_misaligned")]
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
