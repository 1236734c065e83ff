"""Sweep manifest benchmark: what recording one episode costs in a sweep of 10, 1 000 and 100 000 seeds.

    .venv/bin/python bench/manifest.py [--seeds 10 1000 100000] [--episodes N] [--dir DIR] [--json]

For each size, a manifest of that many seeds, every one ended complete with the summary
of a D1 camera run, as a sweep near its end holds it (``executive.manifest``). Then,
as the sweep's driver does per episode, ``started`` and ``ended`` of one seed, each appended
to the log and fsynced: the median and 90th percentile over ``--episodes`` (default 200)
episodes, and the median's ratio to the smallest sweep's. Beside them, once per size: a
whole write of ``manifest.json`` (a sweep does it when it starts and when it stops; before
the log, every episode cost two of them), and a resume's load (``manifest.json`` and its
log of those episodes, every key checked). The files go to a scratch directory under
``--dir`` (default: the system's), so that fsync meets the disk a sweep would use.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from joinery.executive.episode import EpisodeOutcome
from joinery.executive.manifest import LOG, Manifest, SeedEntry, SeedState, SweepSpec

SPEC = SweepSpec(task="/sweeps/d1.yaml", digest="0" * 64, faults={"fasten": 0.3}, gif=False)


def _outcome(seed: int) -> EpisodeOutcome:
    """A D1 episode's outcome, its summary that of a camera run (seed 0 of D1)."""
    audit = {"pose_estimates": {"estimates": 650, "unseen": 1, "beam_position_mm_median": 0.442,
                                "beam_position_mm_p95": 1.093, "beam_angle_deg_median": 0.505,
                                "beam_angle_deg_p95": 0.891, "peg_position_mm_median": 0.446,
                                "peg_position_mm_p95": 0.989},
             "truth_completion": 1.0, "truth_complete": True}
    summary = {"status": "complete", "completion": 1.0, "connections_fastened": 4, "connections_total": 4,
               "beams_placed": 4, "beams_total": 4, "actions_executed": 88, "replans": 0, "plans_failed": 0,
               "failures": {}, "sim_seconds": 138.542, "wall_seconds": 37.129, "seed": seed,
               "reason": "the goal is reached", "audit": audit}
    return EpisodeOutcome(seed=seed, summary=summary, host="node-1", pid=4242, seconds=37.6, max_rss_mb=1038.0)


def _manifest(seeds: int) -> Manifest:
    entry = SeedEntry(state=SeedState.COMPLETE, attempts=1, code_version="0.1.0+bench", outcome=_outcome(0),
                      handed_out=1.7e9, returned=1.7e9 + 18.0)
    return Manifest(spec=SPEC, code_version="0.1.0+bench", seeds=dict.fromkeys(range(seeds), entry))


def measure(seeds: int, episodes: int, scratch: Path) -> dict:
    """Per-episode recording, a whole write and a load, in a sweep of ``seeds`` seeds."""
    directory = scratch / f"sweep_{seeds}"
    manifest = _manifest(seeds)
    outcomes = [_outcome(seed % seeds) for seed in range(episodes)]
    costs = []
    with manifest.recording(directory):
        for index, outcome in enumerate(outcomes):
            seed = index % seeds
            started = time.perf_counter()
            manifest.started(seed)
            manifest.ended(seed, outcome)
            costs.append(time.perf_counter() - started)
        log_bytes = (directory / LOG).stat().st_size
        started = time.perf_counter()
        Manifest.load(directory, "0.1.0+bench")  # what a resume after a kill reads: the file and its log
        load = time.perf_counter() - started
        started = time.perf_counter()
        manifest.save(directory)
        whole = time.perf_counter() - started
    costs.sort()
    return {"seeds": seeds, "episodes": episodes, "episode_ms_median": 1000 * statistics.median(costs),
            "episode_ms_p90": 1000 * costs[int(0.9 * (len(costs) - 1))], "log_bytes_per_episode": log_bytes / episodes,
            "whole_write_seconds": whole, "manifest_mb": (directory / "manifest.json").stat().st_size / 2**20,
            "load_seconds": load}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[10, 1000, 100_000], help="sweep sizes")
    parser.add_argument("--episodes", type=int, default=200, help="episodes recorded per size (default 200)")
    parser.add_argument("--dir", type=Path, default=None, help="where the scratch directory goes")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as scratch:
        rows = [measure(n, args.episodes, Path(scratch)) for n in args.seeds]
    base = rows[0]["episode_ms_median"]
    for row in rows:
        row["ratio"] = row["episode_ms_median"] / base
    if args.json:
        print(json.dumps({"episodes": args.episodes, "sizes": rows}, indent=2))
        return
    print(f"recording an episode (started + ended, each a line appended and fsynced), {args.episodes} episodes "
          "per sweep size; a whole write and a load once")
    header = ("seeds", "ms/episode (median)", "p90", "ratio", "log B/episode", "manifest.json MiB",
              "whole write s", "2 whole writes s (per episode, before the log)", "load s")
    table = [header] + [(f"{r['seeds']:,}", f"{r['episode_ms_median']:.3f}", f"{r['episode_ms_p90']:.3f}",
                         f"{r['ratio']:.2f}x", f"{r['log_bytes_per_episode']:.0f}", f"{r['manifest_mb']:.1f}",
                         f"{r['whole_write_seconds']:.3f}", f"{2 * r['whole_write_seconds']:.3f}",
                         f"{r['load_seconds']:.2f}") for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    for row in table:
        print("  ".join(cell.rjust(width) for cell, width in zip(row, widths, strict=True)))


if __name__ == "__main__":
    main()
