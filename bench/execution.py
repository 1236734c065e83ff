"""Execution benchmark: every shipped task built in simulation, seeded D1 runs with faults, and
thesis Fig. 26.

    .venv/bin/python bench/execution.py [--quick] [--seeds N] [--observation camera|ground_truth] [--json]
    .venv/bin/python bench/execution.py --fig26 [--seeds N] [--plots DIR] [--json]
    (either with [--workers N] [--address ADDR]: the runs on Ray, the main job still alone here;
    the runs' wall times and real-time factors are then those of runs sharing the machine)

Prints the main job (D1 with its GIF, as ``./install.sh`` runs it), then completion,
wall and simulated time, the real-time factor and replans per task (headless), then
the share of seeded D1 runs with fasten failures (p = 0.3) that still complete. Runs
observe as their task files say (by camera) unless ``--observation`` says otherwise;
by camera every run also gives its pose estimates' median errors against the truth
(beam position and angle, peg position), and the beams it saw misaligned (each beam
counted once per stretch of observations showing it so). Targets: every task
completes; >= 95 % of the faulty runs complete; the main job runs at least 5x faster
than real time with its GIF (its wall time includes rendering and writing the GIF).

``--fig26`` runs only the thesis's real-robot experiment: each Easy assembly, N seeds
(default 20), by camera, with the cell's faults (``CELL_FAULTS``); it prints completion
(as the cameras judged it and in truth) at the end and at 580 s, mean and standard
deviation, beside the thesis's 84 % in 580 s; the failures by skill; the knocks seen
(recall), the misalignments seen that followed a knock (precision) and the pushes that
fixed their beam; and writes each assembly's completion against time (mean, ± one
standard deviation, best) to ``DIR/fig26_<assembly>.png``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from collections import Counter
from dataclasses import replace
from pathlib import Path

from joinery.domains.beams.plugin import DEFAULT_OBSERVATION, OBSERVATIONS
from joinery.executive.cluster import ClusterOptions, add_arguments, options_from, run_calls
from joinery.executive.config import load_task
from joinery.executive.record import read_events
from joinery.executive.report import plot_repeats
from joinery.executive.run import run_task

REPO = Path(__file__).resolve().parent.parent
TASKS = REPO / "domains" / "beams" / "data" / "tasks"
QUICK = ("d1", "easy_1", "medium_1", "hard_2")
EASY = ("easy_1", "easy_2", "easy_3")
CELL_FAULTS = {"fasten": 0.1, "putdown_f": 0.1, "pick_up_f": 0.05}
"""Fig. 26's fault rates, after the thesis's real-robot failures (its §5: mostly peg insertion):
a peg dropped instead of pinned, a beam knocked out of place as it is let go in the assembly,
a part slipping out of the hand."""
THESIS_COMPLETION, THESIS_SECONDS = 0.84, 580.0
"""Thesis Fig. 26: on average 84 % of the Easy assemblies completed in 580 s of planning and execution."""


def _episode(task: Path, observation: str | None, seed: int = 0, faults: dict[str, float] | None = None,
             gif: bool = False) -> dict:
    """One run of ``task`` and its figures, its record in a scratch directory of its own (it may run
    in a Ray worker)."""
    config = load_task(task)
    with tempfile.TemporaryDirectory() as scratch:
        out = Path(scratch) / "run"
        config = replace(config, output=out, seed=seed, simulation=replace(config.simulation, gif=gif),
                         task=replace(config.task, observation=observation or config.task.observation),
                         **({"faults": faults} if faults is not None else {}))
        summary = run_task(config).as_dict()
        events = list(read_events(out / "events.jsonl"))
    summary["task"] = task.stem
    summary["realtime_factor"] = summary["sim_seconds"] / max(summary["wall_seconds"], 1e-9)
    estimates = summary.get("audit", {}).get("pose_estimates", {})
    summary["beam_mm"] = estimates.get("beam_position_mm_median", float("nan"))
    summary["beam_deg"] = estimates.get("beam_angle_deg_median", float("nan"))
    summary["peg_mm"] = estimates.get("peg_position_mm_median", float("nan"))
    summary["knocks"] = _knocks(events)
    summary["seen_misaligned"] = summary["knocks"]["seen"]
    summary["curve"] = _completion_curve(events, summary.get("connections_total", 0))
    summary["faults_injected"] = dict(Counter(e["action"].split("(")[0] for e in events if e["kind"] == "fault"))
    return summary


def _at(curve: list[tuple[float, float]], seconds: float) -> float:
    """A completion curve's value at ``seconds`` (its last value before then)."""
    return max((c for t, c in curve if t <= seconds), default=0.0)


def fig26(seeds: int, plots: Path, cluster: ClusterOptions | None = None) -> dict:
    """Thesis Fig. 26 in simulation: each Easy assembly, ``seeds`` seeded runs by camera with
    ``CELL_FAULTS`` (on Ray when ``cluster`` says); completion against time, the failures by
    skill, the knocks seen."""
    report: dict = {"faults": CELL_FAULTS, "seeds": seeds, "assemblies": {}}
    calls = [(TASKS / f"{name}.yaml", None, s, CELL_FAULTS) for name in EASY for s in range(seeds)]
    everything = run_calls(_episode, calls, cluster)
    for index, name in enumerate(EASY):
        runs = everything[index * seeds:(index + 1) * seeds]
        plot = plot_repeats([r["curve"] for r in runs], plots / f"fig26_{name}.png",
                            f"{name}: {seeds} seeds by camera, with the cell's faults",
                            "time: planning and execution (s)")
        report["assemblies"][name] = _fig26_row(runs) | {"plot": str(plot)}
    report["all"] = _fig26_row(everything)
    return report


def _fig26_row(runs: list[dict]) -> dict:
    ends = [r["curve"][-1][0] for r in runs]
    final = [r["curve"][-1][1] for r in runs]
    at_580 = [_at(r["curve"], THESIS_SECONDS) for r in runs]
    failures, faults, knocks = Counter(), Counter(), Counter()
    for r in runs:
        failures.update(r["failures"])
        faults.update(r["faults_injected"])
        knocks.update(r["knocks"])
    return {"runs": len(runs), "complete": sum(r["status"] == "complete" for r in runs),
            "truth_complete": sum(bool(r.get("audit", {}).get("truth_complete")) for r in runs),
            "completion_mean": statistics.mean(final), "completion_std": statistics.pstdev(final),
            "completion_at_580_mean": statistics.mean(at_580), "completion_at_580_std": statistics.pstdev(at_580),
            "seconds_mean": statistics.mean(ends), "seconds_std": statistics.pstdev(ends),
            "replans_median": statistics.median(r["replans"] for r in runs),
            "wall_seconds_median": statistics.median(r["wall_seconds"] for r in runs),
            "failures_by_skill": dict(sorted(failures.items())), "faults_by_skill": dict(sorted(faults.items())),
            "knocks": dict(knocks)}


def _spread(mean: float, std: float, scale: float = 1.0, unit: str = "") -> str:
    return f"{scale * mean:.0f} ± {scale * std:.0f}{unit}"


def _faults_text() -> str:
    return ", ".join(f"{skill} p={p:g}" for skill, p in CELL_FAULTS.items())


def _print_fig26(report: dict) -> None:
    print(f"Thesis Fig. 26 in simulation: each Easy assembly, {report['seeds']} seeds, camera observation, "
          f"faults {_faults_text()}")
    columns = [("assembly", "name"), ("complete", "complete_text"), ("in truth", "truth_text"),
               ("completion", "completion_text"), ("at 580 s", "at_580_text"), ("time s", "time_text"),
               ("replans", "replans_median"), ("wall s", "wall_seconds_median")]
    rows = []
    for name, row in [*report["assemblies"].items(), ("all", report["all"])]:
        rows.append(row | {"name": name, "complete_text": f"{row['complete']}/{row['runs']}",
                           "truth_text": f"{row['truth_complete']}/{row['runs']}",
                           "completion_text": _spread(row["completion_mean"], row["completion_std"], 100, " %"),
                           "at_580_text": _spread(row["completion_at_580_mean"], row["completion_at_580_std"], 100,
                                                  " %"),
                           "time_text": _spread(row["seconds_mean"], row["seconds_std"])})
    print(_table(rows, columns))
    print(f"thesis (real robot, 5 repeats each): {100 * THESIS_COMPLETION:.0f} % completion in "
          f"{THESIS_SECONDS:.0f} s on average")
    every = report["all"]
    print(f"failures by skill (failed actions, each replanned): {every['failures_by_skill']}")
    print(f"faults injected by skill: {every['faults_by_skill']}")
    k = every["knocks"]
    print(f"knocks: {k['knocks_seen']}/{k['knocks']} seen (recall); misalignments seen {k['seen']}, "
          f"{k['seen_true']} after a knock (precision); pushes {k['pushes']}, {k['pushes_fixed']} fixed their beam")
    for name, row in report["assemblies"].items():
        print(f"{name}: completion against time in {row['plot']}")


def _completion_curve(events: list[dict], connections: int) -> list[tuple[float, float]]:
    """(time, completion) after every observation: time is the simulated time plus the planning
    time so far (the thesis's "planning and execution"), completion the connections fastened."""
    curve, planning = [(0.0, 0.0)], 0.0
    for event in events:
        if event["kind"] == "plan":
            planning += event["seconds"]["total"]
        elif event["kind"] == "observation" and connections:
            curve.append((event["t_sim"] + planning, len(event["fastened"]) / connections))
    return curve


def _knocks(events: list[dict]) -> dict[str, int]:
    """Knocks injected and seen, misalignments seen, pushes and those that fixed their beam.

    A knock is seen when an observation after it shows its beam misaligned; a misalignment
    seen (a beam in a new stretch of observations showing it so) is true when a knock of that beam
    came since it was last seen aligned (a lower bound: a neighbour moved by a clumsy
    insertion counts as false); a push fixed its beam when the next observation shows the beam
    aligned.
    """
    counts = dict.fromkeys(("knocks", "knocks_seen", "seen", "seen_true", "pushes", "pushes_fixed"), 0)
    knocked: set[str] = set()
    shown: set[str] = set()
    pushed: str | None = None
    for event in events:
        if event["kind"] == "fault" and "knocked" in event["message"]:
            knocked.add(event["message"].split()[0])
            counts["knocks"] += 1
        elif event["kind"] == "action_end" and event["action"].startswith("push(") and event["status"] != "skipped":
            pushed = event["action"][:-1].split(", ")[-1]
            counts["pushes"] += 1
        elif event["kind"] == "observation":
            now = set(event.get("misaligned", []))
            for beam in now - shown:
                counts["seen"] += 1
                if beam in knocked:
                    counts["seen_true"] += 1
                    counts["knocks_seen"] += 1
                    knocked.discard(beam)
            if pushed is not None:
                counts["pushes_fixed"] += pushed not in now
                pushed = None
            shown = now
    return counts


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
    parser.add_argument("--observation", choices=OBSERVATIONS,
                        help="how the runs observe the beams and pegs (default: the task files', camera)")
    parser.add_argument("--fig26", action="store_true",
                        help="only thesis Fig. 26: each Easy assembly, --seeds seeds, camera, the cell's faults")
    parser.add_argument("--plots", type=Path, default=Path("runs/bench"), help="where Fig. 26's plots go")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_arguments(parser, "one run after another in this process")
    args = parser.parse_args()
    cluster = options_from(args)
    if args.fig26:
        report = fig26(args.seeds, args.plots, cluster)
        if args.json:
            print(json.dumps(report, indent=2))
        else:
            _print_fig26(report)
        return
    seeds = 5 if args.quick else args.seeds
    tasks = [TASKS / f"{t}.yaml" for t in QUICK] if args.quick else sorted(TASKS.glob("*.yaml"))
    seen = args.observation
    main_job = _episode(TASKS / "d1.yaml", seen, gif=True)  # alone in this process: its wall time is a figure
    calls = [(t, seen) for t in tasks] + [(TASKS / "d1.yaml", seen, s, {"fasten": 0.3}) for s in range(seeds)]
    runs = run_calls(_episode, calls, cluster)
    shipped, faulty = runs[:len(tasks)], runs[len(tasks):]
    completed = sum(1 for r in faulty if r["status"] == "complete")
    report = {
        "observation": args.observation or DEFAULT_OBSERVATION,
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
