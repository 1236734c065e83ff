"""A sweep's figures from its seeds' outcomes, and their table (pure: no I/O).

Completion is the share of the episodes that ran (complete, incomplete or ended in an
error) that reached their goal, with its Wilson score interval; episodes that failed (raised,
or lost their worker) ran no task and are listed apart, as are the seeds not run yet.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Mapping
from typing import Any

from scipy.stats import binomtest

from .manifest import RAN, SeedEntry, SeedState

CONFIDENCE = 0.95
SLOWEST = 5
"""Seeds named in the slowest list."""


def wilson_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (0..1 both when nothing was tried)."""
    if trials == 0:
        return 0.0, 1.0
    interval = binomtest(successes, trials).proportion_ci(confidence_level=confidence, method="wilson")
    return float(interval.low), float(interval.high)


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def aggregate(seeds: Mapping[int, SeedEntry]) -> dict[str, Any]:
    """The sweep's figures (JSON-ready) from every seed's manifest entry."""
    ran = {s: e.outcome.summary for s, e in seeds.items()  # a pending seed may keep an earlier attempt's outcome
           if e.state in RAN and e.outcome is not None and e.outcome.summary is not None}
    outcomes = [e.outcome for e in seeds.values() if e.outcome is not None]
    complete = sum(summary["status"] == "complete" for summary in ran.values())
    low, high = wilson_interval(complete, len(ran))
    failures: Counter[str] = Counter()
    for summary in ran.values():
        failures.update(summary.get("failures", {}))
    audited = [bool(s["audit"]["truth_complete"]) for s in ran.values() if "truth_complete" in s.get("audit", {})]
    walls = sorted(((s["wall_seconds"], seed) for seed, s in ran.items()), reverse=True)
    return {
        "seeds": len(seeds),
        "states": {str(state): sum(e.state is state for e in seeds.values()) for state in SeedState},
        "ran": len(ran),
        "complete": complete,
        "completion_fraction": complete / len(ran) if ran else None,
        "completion_interval": [low, high],
        "confidence": CONFIDENCE,
        "truth_complete": sum(audited) if audited else None,
        "completion_mean": statistics.mean(s["completion"] for s in ran.values()) if ran else None,
        "replans_median": _median([s["replans"] for s in ran.values()]),
        "realtime_factor_median": _median([s["sim_seconds"] / s["wall_seconds"] for s in ran.values()
                                           if s["wall_seconds"] > 0]),
        "sim_seconds_median": _median([s["sim_seconds"] for s in ran.values()]),
        "wall_seconds_median": _median([s["wall_seconds"] for s in ran.values()]),
        "failures_by_skill": dict(sorted(failures.items())),
        "slowest": [{"seed": seed, "wall_seconds": wall, "status": ran[seed]["status"]}
                    for wall, seed in walls[:SLOWEST]],
        "failed": [{"seed": seed, "error": e.outcome.error if e.outcome else e.note}
                   for seed, e in sorted(seeds.items()) if e.state is SeedState.FAILED],
        "episode_seconds_median": _median([o.seconds for o in outcomes if o.seconds]),
        "overhead_seconds_median": _median([e.overhead for e in seeds.values() if e.overhead is not None]),
        "worker_memory_mb_max": max((o.max_rss_mb for o in outcomes), default=None),
        "hosts": dict(Counter(o.host for o in outcomes)),
    }


def _number(value: float | None, digits: int = 1, unit: str = "") -> str:
    return "-" if value is None else f"{value:.{digits}f}{unit}"


def render(name: str, figures: Mapping[str, Any]) -> str:
    """The figures as a two-column table, then the slowest and the failed seeds."""
    low, high = figures["completion_interval"]
    fraction = figures["completion_fraction"]
    states = figures["states"]
    rows = [
        ("episodes", f"{figures['seeds']} seeds: " + ", ".join(f"{n} {s}" for s, n in states.items() if n)),
        ("complete", f"{figures['complete']}/{figures['ran']} = {_number(fraction and 100 * fraction, 0, ' %')}, "
                     f"{100 * figures['confidence']:.0f} % Wilson interval {100 * low:.0f}-{100 * high:.0f} %"),
        ("complete in truth", "-" if figures["truth_complete"] is None
         else f"{figures['truth_complete']}/{figures['ran']}"),
        ("mean completion", _number(figures["completion_mean"] and 100 * figures["completion_mean"], 0, " %")),
        ("median replans", _number(figures["replans_median"])),
        ("median real-time factor", _number(figures["realtime_factor_median"], 1, "x")),
        ("median episode", f"{_number(figures['sim_seconds_median'])} s simulated, "
                           f"{_number(figures['wall_seconds_median'])} s wall"),
        ("failures by skill", ", ".join(f"{k} {v}" for k, v in figures["failures_by_skill"].items()) or "none"),
        ("slowest seeds", ", ".join(f"{r['seed']} ({r['wall_seconds']:.0f} s, {r['status']})"
                                    for r in figures["slowest"]) or "-"),
        ("overhead per episode", f"{_number(figures['overhead_seconds_median'], 2)} s median beyond the episode's "
                                 f"{_number(figures['episode_seconds_median'])} s in its worker"),
        ("worker memory", _number(figures["worker_memory_mb_max"], 0, " MiB at most")),
    ]
    width = max(len(label) for label, _ in rows)
    lines = [f"{name}: sweep of {figures['seeds']} seeds"] + [f"  {label:<{width}}  {text}" for label, text in rows]
    lines += [f"  failed seed {r['seed']}: {r['error']}" for r in figures["failed"]]
    return "\n".join(lines)
