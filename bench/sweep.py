"""Sweep benchmark: seeded faulty D1 episodes one after another in one process, and as
``joinery sweep`` runs them on a local Ray with 1 and 2 workers, side by side in one run.

    .venv/bin/python bench/sweep.py [--seeds N] [--workers W ...] [--faults SKILL=P ...] [--json]

Every mode runs the same episodes (D1, seeds 0..N-1, default 20, fasten faults p = 0.3, no
GIF) through the same ``executive.episode.run_episode``: serially in this process, then by
``executive.sweep.run_sweep`` (manifest, records, progress and all) with each number of
workers, Ray started and shut down inside the measured wall time. Per mode it prints the
wall time and the speedup over serial, the median episode time inside its worker, the
overhead per episode (from handing it out to its outcome coming back, beyond the episode's
own time) and its share of an episode, and the peak memory of a worker. Ray's start and
shut-down are measured apart (median of three). Then a projection for more workers: the
measured episode times (of the widest run) dealt out in seed order to W slots, each with
the measured overhead, plus the start. Target: 2 workers >= 1.7x serial.
"""

from __future__ import annotations

import argparse
import heapq
import json
import resource
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from joinery.executive.cluster import Cluster, ClusterOptions
from joinery.executive.config import load_task, parse_faults
from joinery.executive.episode import run_episode
from joinery.executive.manifest import Manifest, code_version
from joinery.executive.sweep import SweepRequest, run_sweep, seed_directory

REPO = Path(__file__).resolve().parent.parent
D1 = REPO / "domains" / "beams" / "data" / "tasks" / "d1.yaml"
PROJECTED = (2, 4, 8, 16, 32)


def _config(faults: dict[str, float]):
    config = load_task(D1)
    return replace(config, faults=faults, simulation=replace(config.simulation, gif=False))


def serial(seeds: int, faults: dict[str, float], scratch: Path) -> dict:
    """The episodes one after another in this process."""
    config = _config(faults)
    started = time.monotonic()
    outcomes = [run_episode(config, s, seed_directory(scratch / "serial", s)) for s in range(seeds)]
    return {"mode": "serial", "wall_seconds": time.monotonic() - started,
            "episode_seconds": [o.seconds for o in outcomes], "statuses": [o.status for o in outcomes],
            "short": {o.seed: _why(o.summary, o.error) for o in outcomes if o.status != "complete"},
            "overhead_seconds_median": 0.0,
            "worker_memory_mb_max": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def swept(seeds: int, faults: dict[str, float], workers: int, scratch: Path) -> dict:
    """The episodes as ``joinery sweep --workers W`` runs them."""
    out = scratch / f"workers_{workers}"
    request = SweepRequest(config=_config(faults), out=out, seeds=tuple(range(seeds)),
                           cluster=ClusterOptions(workers=workers))
    started = time.monotonic()
    figures = run_sweep(request, progress=False)
    wall = time.monotonic() - started
    entries = Manifest.load(out, code_version()).seeds
    return {"mode": f"ray, {workers} worker{'s' * (workers > 1)}", "workers": workers, "wall_seconds": wall,
            "episode_seconds": [entries[s].outcome.seconds for s in range(seeds)],  # type: ignore[union-attr]
            "statuses": [entries[s].state.value for s in range(seeds)],
            "short": {s: _why(e.outcome.summary, e.outcome.error) for s, e in entries.items()
                      if e.outcome is not None and e.state.value != "complete"},
            "overhead_seconds_median": figures["overhead_seconds_median"],
            "worker_memory_mb_max": figures["worker_memory_mb_max"]}


def _why(summary: dict | None, error: str | None) -> str:
    """Why an episode did not complete, in a few words."""
    if summary is None:
        return str(error)
    return f"{summary['status']}: {summary['reason']}"


def ray_start(times: int = 3) -> dict:
    """Seconds to start a local Ray and to shut it down (medians)."""
    starts, stops = [], []
    for _ in range(times):
        with Cluster(ClusterOptions(workers=2)) as cluster:
            starts.append(cluster.start_seconds)
            stopping = time.monotonic()
        stops.append(time.monotonic() - stopping)
    return {"start_seconds": statistics.median(starts), "shutdown_seconds": statistics.median(stops)}


def projected(episodes: list[float], overhead: float, start: float, workers: int) -> float:
    """Wall seconds to deal ``episodes`` out in order to ``workers`` slots (each next to the slot
    free first), each taking ``overhead`` more, after ``start``."""
    free = [0.0] * workers
    for seconds in episodes:
        heapq.heappush(free, heapq.heappop(free) + seconds + overhead)
    return start + max(free)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="episodes per mode (default 20)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="Ray worker counts (default 1 2)")
    parser.add_argument("--faults", nargs="+", default=["fasten=0.3"], metavar="SKILL=P")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()
    faults = parse_faults(args.faults)
    with tempfile.TemporaryDirectory() as scratch:
        modes = [serial(args.seeds, faults, Path(scratch))]
        modes += [swept(args.seeds, faults, w, Path(scratch)) for w in args.workers]
    start = ray_start()
    base = modes[0]["wall_seconds"]
    for mode in modes:
        episode = statistics.median(mode["episode_seconds"])
        mode |= {"speedup": base / mode["wall_seconds"], "episode_seconds_median": episode,
                 "overhead_share": (mode["overhead_seconds_median"] or 0.0) / episode,
                 "complete": mode["statuses"].count("complete")}
    widest = modes[-1]
    projection = {w: args.seeds * statistics.mean(modes[0]["episode_seconds"])
                  / projected(widest["episode_seconds"], widest["overhead_seconds_median"] or 0.0,
                              start["start_seconds"], w) for w in PROJECTED}
    report = {"seeds": args.seeds, "faults": faults, "modes": modes, "ray": start,
              "projected_speedup": projection, "projected_from": widest["mode"]}
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"D1, seeds 0..{args.seeds - 1}, faults {faults}, no GIF: the same episodes serially and on Ray")
    header = ("mode", "wall s", "speedup", "complete", "episode s (median)", "overhead s/episode", "share",
              "worker MiB")
    rows = [header] + [(m["mode"], f"{m['wall_seconds']:.1f}", f"{m['speedup']:.2f}x",
                        f"{m['complete']}/{args.seeds}", f"{m['episode_seconds_median']:.1f}",
                        f"{m['overhead_seconds_median'] or 0.0:.2f}", f"{100 * m['overhead_share']:.1f} %",
                        f"{m['worker_memory_mb_max']:.0f}") for m in modes]
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    for row in rows:
        print("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)))
    for mode in modes:
        for seed, why in mode["short"].items():
            print(f"{mode['mode']}: seed {seed} did not complete ({why})")
    print(f"Ray: start {start['start_seconds']:.2f} s, shut-down {start['shutdown_seconds']:.2f} s (medians of 3)")
    print(f"projected from {widest['mode']}'s episode times, overhead and the start, as speedup over serial: "
          + ", ".join(f"{w} workers {s:.1f}x" for w, s in projection.items()))


if __name__ == "__main__":
    main()
