"""A sweep's figures from its manifest entries: the Wilson interval, what counts as ran, the table."""

from __future__ import annotations

import pytest

from joinery.executive.aggregate import aggregate, render, wilson_interval
from joinery.executive.episode import EpisodeOutcome
from joinery.executive.manifest import SeedEntry, SeedState


@pytest.mark.parametrize(("k", "n", "low", "high"), [(19, 20, 0.7639, 0.9911), (20, 20, 0.8389, 1.0),
                                                     (0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634)])
def test_the_wilson_interval_matches_the_closed_form(k, n, low, high):
    assert wilson_interval(k, n) == pytest.approx((low, high), abs=1e-4)


def test_nothing_tried_tells_nothing():
    assert wilson_interval(0, 0) == (0.0, 1.0)


def _entry(seed: int, status: str, wall: float, replans: int = 0, failures: dict | None = None) -> SeedEntry:
    summary = {"status": status, "completion": 1.0 if status == "complete" else 0.25, "replans": replans,
               "failures": failures or {}, "sim_seconds": 100.0, "wall_seconds": wall, "seed": seed,
               "audit": {"truth_complete": status == "complete"}}
    return SeedEntry(state=SeedState(status), attempts=1, handed_out=1000.0, returned=1000.0 + wall + 3.0 + seed,
                     outcome=EpisodeOutcome(seed=seed, summary=summary, host="a", seconds=wall + 2.0,
                                            max_rss_mb=500.0 + seed))


def test_figures_count_the_episodes_that_ran_and_list_the_failed_apart():
    seeds = {0: _entry(0, "complete", 10.0, 1, {"fasten": 1}), 1: _entry(1, "complete", 30.0, 3, {"fasten": 2}),
             2: _entry(2, "incomplete", 20.0, 10, {"fasten": 5, "push": 1}),
             3: SeedEntry(state=SeedState.FAILED, attempts=1,
                          outcome=EpisodeOutcome(seed=3, error="RuntimeError: boom", host="b", max_rss_mb=900.0)),
             4: SeedEntry()}
    figures = aggregate(seeds)
    assert figures["seeds"] == 5 and figures["ran"] == 3 and figures["complete"] == 2
    assert figures["completion_fraction"] == pytest.approx(2 / 3)
    assert figures["completion_interval"] == pytest.approx(wilson_interval(2, 3))
    assert figures["truth_complete"] == 2
    assert figures["states"] == {"pending": 1, "running": 0, "complete": 2, "incomplete": 1, "error": 0, "failed": 1}
    assert figures["replans_median"] == 3 and figures["realtime_factor_median"] == pytest.approx(5.0)
    assert figures["failures_by_skill"] == {"fasten": 8, "push": 1}
    assert [r["seed"] for r in figures["slowest"]] == [1, 2, 0]
    assert figures["failed"] == [{"seed": 3, "error": "RuntimeError: boom"}]
    assert figures["worker_memory_mb_max"] == 900.0 and figures["hosts"] == {"a": 3, "b": 1}
    assert figures["episode_seconds_median"] == 22.0 and figures["overhead_seconds_median"] == pytest.approx(2.0)
    table = render("d1", figures)
    assert "2/3 = 67 %, 95 % Wilson interval 21-94 %" in table
    assert "2.00 s median beyond the episode's 22.0 s in its worker" in table
    assert "failed seed 3: RuntimeError: boom" in table and "1 (30 s, complete)" in table


def test_a_sweep_with_nothing_ended_has_empty_figures():
    figures = aggregate({0: SeedEntry(), 1: SeedEntry()})
    assert figures["ran"] == 0 and figures["completion_fraction"] is None and figures["replans_median"] is None
    assert "0/0 = -" in render("d1", figures)


def test_a_seed_stopped_while_it_ran_again_does_not_count_its_earlier_outcome():
    earlier = _entry(0, "error", 10.0)
    figures = aggregate({0: SeedEntry(state=SeedState.PENDING, attempts=2, outcome=earlier.outcome),
                         1: _entry(1, "complete", 10.0)})
    assert figures["ran"] == 1 and figures["complete"] == 1 and figures["states"]["pending"] == 1
