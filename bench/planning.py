"""Planning benchmark: per-layer times, plan lengths, memory, and Fast Downward as a peer.

Cases: the thesis domains D1-D4, the plannable RAMP assemblies and ladders. Each case
runs in a fresh process, N times: three layers, three layers without location
pruning and two layers (the REBA baseline, under a time limit), then Fast Downward
lama-first on the exported coarse task; blind A* (optimal) runs once to give the
shortest coarse plan. Medians are printed beside the thesis's figures; ratios are
taken within each run, then their median.

Budget rules: a mode whose run took longer than REPEAT_LIMIT_S (or timed out) is not
repeated; within a family (thesis domains, ladders: ordered by size) a mode that timed
out is skipped for the larger cases. Peak memory is the resident-set high-water mark
(Linux ``/proc``; clingo allocates in C, beyond tracemalloc's reach) of this process plus
its solver process (every mode has a time limit, so clingo runs there), reset before each
mode of the first run, whose modes run in the order three, unpruned, two: a figure
also holds what the earlier modes left resident. Fast Downward reports its own peak.

    .venv/bin/python bench/planning.py [--quick] [--runs N] [--json]
"""

from __future__ import annotations

import argparse
import json
import logging
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from joinery.domains.beams.model.ladder import write_ladder
from joinery.domains.beams.planning.pddl import coarse_actions, write_pddl
from joinery.domains.beams.planning.task import BeamTask
from joinery.errors import JoineryError
from joinery.planners import child
from joinery.planners.peer import PeerResult, fast_downward, fast_downward_driver
from joinery.planners.pipeline import PlanOptions, plan_task
from joinery.planners.result import PlanResult, PlanStatus
from joinery.planners.validate import replay

log = logging.getLogger(__name__)

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "domains" / "beams" / "data"
RAMP = REPO.parent / "shared" / "ramp"
RAMP_PLANNABLE = ("easy_1", "easy_2", "easy_3", "medium_1", "medium_2", "medium_3", "hard_2")
THESIS = {  # abstract/coarse/fine steps and seconds, thesis Tables 4 and 5 (Ryzen 7 3700X)
    "d1": ((3, 50, 83), (0.25, 17.1, 34.0)),
    "d2": ((4, 74, 125), (0.27, 30.2, 62.4)),
    "d3": ((5, 91, 166), (0.36, 68.1, 108.2)),
    "d4": ((6, 125, 214), (0.80, 113.8, 216.8)),
}
REBA_D1 = (267.9, 33.8)
"""Thesis two-layer (REBA) D1: coarse and fine seconds."""
THREE_LAYER_LIMIT_S = 600.0
"""Safety limit for the three-layer runs (they take seconds)."""
REPEAT_LIMIT_S = 10.0
"""A mode whose run takes longer than this is measured once."""
LAYERS = ("abstract", "coarse", "fine", "total")
OPTIMAL_SEARCH = "astar(blind())"
"""Fast Downward search that proves the shortest coarse plan (blind: it supports axioms)."""


@dataclass(frozen=True)
class Settings:
    """What one benchmark invocation measures: runs per case, ladder sizes (rungs), RAMP
    assemblies, and the time limits (seconds) of two layers, lama-first and blind A*."""

    runs: int
    ladders: tuple[int, ...]
    ramp: tuple[str, ...]
    two_layer_limit: float
    fd_limit: float
    optimal_limit: float


DEFAULT = Settings(5, (2, 3, 4, 6, 8, 12, 16), RAMP_PLANNABLE, 60.0, 60.0, 30.0)
QUICK = Settings(1, (2, 4, 8), ("easy_1", "medium_1", "hard_2"), 10.0, 10.0, 10.0)


@dataclass(frozen=True)
class Case:
    """One assembly to benchmark; ``family`` orders cases by size for skipping."""

    name: str
    family: str
    assembly: str
    beams: str


# -- measuring, in the case's own process ----------------------------------------
def _reset_peak() -> float:
    """Reset the resident-set high-water marks of this process and of its idle solver processes
    to their current sizes (Linux); return the kernel's mark of the ended children, MiB."""
    for pid in ("self", *child.pids()):
        Path(f"/proc/{pid}/clear_refs").write_text("5")
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def _hwm_mib(pid: int | str) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise OSError(f"/proc/{pid}/status has no VmHWM line")


def _peak_mib(ended_before: float) -> float:
    """This process's high-water mark since the last reset plus its solver processes' (searches
    under a time limit run there, ``planners/child.py``): the largest idle one's, or the kernel's
    mark of ended children where that rose since the reset (a search killed at its limit), MiB."""
    ended = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    solvers = [_hwm_mib(pid) for pid in child.pids()] + ([ended] if ended > ended_before else [])
    return _hwm_mib("self") + max(solvers, default=0.0)


def _plan_record(result: PlanResult) -> dict:
    return {"status": result.status.value, "seconds": {k: result.seconds.get(k, 0.0) for k in LAYERS},
            "steps": {"abstract": len(result.abstract), "coarse": len(result.coarse), "fine": len(result.fine)}}


def _peer_record(task: BeamTask, result: PeerResult) -> dict:
    """Fast Downward's outcome; its plan is replayed through the coarse system."""
    record = {"status": result.status.value, "seconds": result.seconds, "steps": len(result.actions), "valid": None,
              "peak_mib": result.peak_kib / 1024}
    if result.status is PlanStatus.SOLVED:
        try:
            states = replay(task.coarse_system, task.coarse_initial(), coarse_actions(task, result.actions),
                            "fast downward")
            record["valid"] = all(g in states[-1] for g in task.full_goal())
        except JoineryError as exc:
            record["valid"], record["why"] = False, str(exc)
    return record


def _took(record: dict) -> float:
    seconds = record["seconds"]
    return seconds["total"] if isinstance(seconds, dict) else seconds


def _measure(spec: dict) -> dict:
    """Run one case up to ``spec["runs"]`` times in this process; return what was measured."""
    task = BeamTask.load(spec["assembly"], spec["beams"])
    out: dict = {"objects": len(task.assembly.movable) + len(task.assembly.pegs), "runs": [], "peak_mib": {}}
    modes = {"three": PlanOptions(time_limit=THREE_LAYER_LIMIT_S),
             "unpruned": PlanOptions(prune=False, time_limit=THREE_LAYER_LIMIT_S),
             "two": PlanOptions(layers=2, time_limit=spec["two_layer_limit"])}
    active = {"three", "unpruned"} | ({"two"} if spec["two_layers"] else set()) | ({"fd"} if spec["fd"] else set())
    with tempfile.TemporaryDirectory(prefix="joinery-bench-") as work:
        domain, problem = write_pddl(task, work)
        for index in range(spec["runs"]):
            run: dict = {}
            for mode, options in modes.items():
                if mode in active:
                    ended = _reset_peak()
                    run[mode] = _plan_record(plan_task(task, options))
                    if index == 0:
                        out["peak_mib"][mode] = _peak_mib(ended)
            if "fd" in active:
                run["fd"] = _peer_record(task, fast_downward(domain, problem, spec["fd_limit"]))
            out["runs"].append(run)
            active -= {m for m, r in run.items()
                       if r["status"] == PlanStatus.TIMEOUT.value or _took(r) > REPEAT_LIMIT_S}
            if not active:
                break
        if spec["optimal"]:
            optimal = fast_downward(domain, problem, spec["optimal_limit"], search=OPTIMAL_SEARCH)
            out["optimal"] = _peer_record(task, optimal)
    return out


# -- the parent: cases, skipping, aggregation, tables ----------------------------------
def _cases(settings: Settings, ladder_dir: Path) -> list[Case]:
    cases = [Case(d, "thesis", str(DATA / f"{d}.xml"), str(DATA / "ramp_beams.xml")) for d in THESIS]
    if RAMP.is_dir():
        cases += [Case(f"assembly_{n}", "ramp", str(RAMP / f"assembly_{n}.xml"), str(RAMP / "thesis" / "beamset.xml"))
                  for n in settings.ramp]
    else:
        log.warning("%s is missing: no RAMP cases", RAMP)
    for n in settings.ladders:
        assembly, beams = write_ladder(n, ladder_dir)
        cases.append(Case(f"ladder_{n}", "ladder", str(assembly), str(beams)))
    return cases


def _run_child(spec: dict) -> dict:
    command = [sys.executable, str(Path(__file__).resolve()), "--child", json.dumps(spec)]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    return json.loads(done.stdout)


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _summary(case: Case, measured: dict, skipped: dict[str, str]) -> dict:
    """Medians over the runs, ratios per run then their median."""
    runs = measured.get("runs", [])
    row: dict = {"case": case.name, "family": case.family, "objects": measured.get("objects"),
                 "error": measured.get("error"), "skipped": skipped, "runs": len(runs),
                 "peak_mib": measured.get("peak_mib"),
                 "optimal": measured.get("optimal")}
    for mode in ("three", "unpruned", "two", "fd"):
        records = [r[mode] for r in runs if mode in r]
        if not records:
            continue
        solved = [r for r in records if r["status"] == PlanStatus.SOLVED.value]
        status = PlanStatus.SOLVED.value if len(solved) == len(records) else records[-1]["status"]
        summary: dict = {"status": status, "n": len(records)}
        if mode == "fd":
            summary["seconds"] = _median([r["seconds"] for r in records])
            summary["steps"] = solved[0]["steps"] if solved else None
            summary["valid"] = all(r["valid"] for r in solved) if solved else None
            summary["peak_mib"] = max(r["peak_mib"] for r in records)
        elif solved:
            summary["seconds"] = {k: _median([r["seconds"][k] for r in solved]) for k in LAYERS}
            summary["steps"] = solved[0]["steps"]
        row[mode] = summary
    paired = [r for r in runs if all(r.get(m, {}).get("status") == PlanStatus.SOLVED.value for m in ("three", "two"))]
    row["two_over_three"] = _median([r["two"]["seconds"]["total"] / r["three"]["seconds"]["total"] for r in paired])
    pruned = [r for r in runs
              if all(r.get(m, {}).get("status") == PlanStatus.SOLVED.value for m in ("three", "unpruned"))
              and r["unpruned"]["seconds"]["fine"] > 0]
    row["prune_ratio"] = _median([r["three"]["seconds"]["fine"] / r["unpruned"]["seconds"]["fine"] for r in pruned])
    fd = [r for r in runs if all(r.get(m, {}).get("status") == PlanStatus.SOLVED.value for m in ("three", "fd"))]
    row["coarse_over_fd"] = _median([r["three"]["seconds"]["coarse"] / r["fd"]["seconds"] for r in fd])
    return row


def _benchmark(settings: Settings, progress: bool) -> list[dict]:
    have_fd = fast_downward_driver() is not None
    if not have_fd:
        log.warning("Fast Downward is not installed: no peer columns")
    rows = []
    with tempfile.TemporaryDirectory(prefix="joinery-ladders-") as ladder_dir:
        timed_out: dict[tuple[str, str], str] = {}  # (family, mode) -> the case that timed out
        for case in _cases(settings, Path(ladder_dir)):
            skipped = {m: f"{timed_out[(case.family, m)]} timed out"
                       for m in ("two", "fd", "optimal") if (case.family, m) in timed_out}
            spec = {**asdict(settings), **asdict(case), "two_layers": "two" not in skipped,
                    "fd": have_fd and "fd" not in skipped, "optimal": have_fd and "optimal" not in skipped}
            started = time.monotonic()
            row = _summary(case, _run_child(spec), skipped)
            if progress:
                print(f"  {case.name}: {time.monotonic() - started:.1f} s", file=sys.stderr, flush=True)
            if case.family != "ramp":
                for mode in ("two", "fd"):
                    if row.get(mode, {}).get("status") == PlanStatus.TIMEOUT.value:
                        timed_out[(case.family, mode)] = case.name
                if (row.get("optimal") or {}).get("status") == PlanStatus.TIMEOUT.value:
                    timed_out[(case.family, "optimal")] = case.name
            rows.append(row)
    return rows


def _fmt(value: object, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _table(title: str, header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    lines = [title, "  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(lines)


def _steps(mode: dict | None) -> str:
    if not mode or not mode.get("steps"):
        return mode["status"] if mode else "-"
    s = mode["steps"]
    return f"{s['abstract']}/{s['coarse']}/{s['fine']}"


def _status_or(mode: dict | None, value: str, skipped: str | None = None) -> str:
    if skipped:
        return "skipped"
    if not mode:
        return "-"
    return value if mode["status"] == PlanStatus.SOLVED.value else mode["status"]


def _ratio(row: dict, two: dict | None, settings: Settings) -> str:
    """Two-layer over three-layer total time; a lower bound when two layers timed out."""
    total = (((row.get("three") or {}).get("seconds")) or {}).get("total")
    if two and two["status"] == PlanStatus.TIMEOUT.value and total:
        return f">{settings.two_layer_limit / total:.0f}"
    return _fmt(row["two_over_three"], 1)


def _solved_steps(mode: dict | None) -> int | None:
    return mode.get("steps") if mode and mode["status"] == PlanStatus.SOLVED.value else None


def _gap(ours: int | None, optimum: int | None) -> str:
    """Our coarse length against the shortest (A*, else the two-layer optimum): '0', '+k', or '?'."""
    if ours is None or optimum is None:
        return "?"
    return "0" if ours == optimum else (f"+{ours - optimum}" if ours > optimum else f"BELOW OPTIMUM {ours - optimum}")


def _render(rows: list[dict], settings: Settings) -> str:
    out = []
    three = []
    for r in rows:
        t = r.get("three") or {}
        s = t.get("seconds") or {}
        three.append((r["case"], _fmt(r["objects"]), _steps(t or None),
                      *(_fmt(s.get(k), 3) for k in LAYERS), _fmt((r["peak_mib"] or {}).get("three"), 0),
                      _fmt(t.get("n")), r["error"] or ""))
    out.append(_table(f"Three layers (median of up to {settings.runs} runs; seconds; peak RSS MiB)",
                      ("case", "objects", "steps a/c/f", "abstract", "coarse", "fine", "total", "MiB", "runs", ""),
                      three))

    two = []
    for r in rows:
        t, u = r.get("two"), r.get("unpruned") or {}
        skip = r["skipped"].get("two")
        ts = (t or {}).get("seconds") or {}
        coarse_steps = str(t["steps"]["coarse"]) if t and t.get("steps") else None
        two.append((r["case"], _status_or(t, coarse_steps or "", skip), _status_or(t, _fmt(ts.get("coarse"), 2), skip),
                    _status_or(t, _fmt(ts.get("fine"), 2), skip), _status_or(t, _fmt(ts.get("total"), 2), skip),
                    _ratio(r, t, settings), _fmt((r["peak_mib"] or {}).get("two") or None, 0),
                    _fmt((u.get("seconds") or {}).get("fine"), 3), _fmt(r["prune_ratio"], 2),
                    f"{_fmt((t or {}).get('n'))}/{_fmt(u.get('n'))}", skip or ""))
    out.append(_table(f"Two layers (REBA baseline, limit {settings.two_layer_limit:g} s) and fine-layer pruning",
                      ("case", "2L coarse steps", "2L coarse s", "2L fine s", "2L total s", "2L/3L total",
                       "2L MiB", "fine s unpruned", "pruned/unpruned fine", "runs 2L/unpruned", "note"), two))

    peer = []
    for r in rows:
        fd, opt = r.get("fd"), r.get("optimal")
        ours = ((r.get("three") or {}).get("steps") or {}).get("coarse")
        lama = _solved_steps(fd)
        optimum = _solved_steps(opt)
        two = ((r.get("two") or {}).get("steps") or {}).get("coarse")
        known = optimum if optimum is not None else two
        warnings = []
        if not all(x in (None, True) for x in ((fd or {}).get("valid"), (opt or {}).get("valid"))):
            warnings.append("FD PLAN FAILED REPLAY")
        if known is not None and lama is not None and lama < known:
            warnings.append("LAMA BELOW OPTIMUM")
        if optimum is not None and two is not None and optimum != two:
            warnings.append(f"2L OPTIMUM {two} != A* {optimum}")
        peer.append((r["case"], _status_or(fd, str(lama), r["skipped"].get("fd")),
                     _status_or(fd, _fmt((fd or {}).get("seconds"), 2), r["skipped"].get("fd")),
                     _fmt(r["coarse_over_fd"], 2), _fmt(ours),
                     "-" if ours is None or lama is None else ("yes" if ours <= lama else "NO"),
                     _status_or(opt, str(optimum), r["skipped"].get("optimal")),
                     _status_or(opt, _fmt((opt or {}).get("seconds"), 1), r["skipped"].get("optimal")),
                     _gap(ours, known), _fmt((fd or {}).get("peak_mib"), 0), _fmt((fd or {}).get("n")),
                     "; ".join(warnings)))
    out.append(_table(f"Fast Downward on the exported coarse task (lama-first limit {settings.fd_limit:g} s; "
                      f"blind A* limit {settings.optimal_limit:g} s, one run)",
                      ("case", "lama steps", "lama s", "our coarse s / lama s", "our coarse steps", "ours <= lama",
                       "A* steps", "A* s", "ours - optimum", "lama MiB", "lama runs", ""), peer))

    thesis = []
    for r in rows:
        if r["case"] not in THESIS:
            continue
        (ta, tc, tf), (sa, sc, sf) = THESIS[r["case"]]
        t = r.get("three") or {}
        s = t.get("seconds") or {}
        thesis.append((r["case"], f"{ta}/{tc}/{tf}", _steps(t or None), f"{sa:g}/{sc:g}/{sf:g}",
                       "/".join(_fmt(s.get(k), 2) for k in ("abstract", "coarse", "fine")),
                       _fmt(sa + sc + sf, 1), _fmt(s.get("total"), 2)))
    d1 = next((r for r in rows if r["case"] == "d1"), {})
    two_d1 = (d1.get("two") or {}).get("seconds") or {}
    thesis.append(("d1 two layers", "-", "-", f"-/{REBA_D1[0]:g}/{REBA_D1[1]:g}",
                   "-/" + "/".join(_fmt(two_d1.get(k), 2) for k in ("coarse", "fine")),
                   _fmt(sum(REBA_D1), 1), _fmt(two_d1.get("total"), 2)))
    out.append(_table("Thesis (Ryzen 7 3700X, SPARC -> clingo) beside ours (this machine); steps and seconds a/c/f",
                      ("domain", "thesis steps", "our steps", "thesis s", "our s", "thesis total s", "our total s"),
                      thesis))
    return "\n\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one run, fewer cases, short limits (about 2 minutes)")
    parser.add_argument("--runs", type=int, default=None,
                        help=f"runs per case (default {DEFAULT.runs}; 1 with --quick)")
    parser.add_argument("--json", action="store_true", help="print the summaries as one JSON object")
    parser.add_argument("--child", metavar="SPEC", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR if args.child else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    if args.child:
        print(json.dumps(_measure(json.loads(args.child))))
        return 0
    settings = QUICK if args.quick else DEFAULT
    if args.runs is not None:
        settings = replace(settings, runs=args.runs)
    started = time.monotonic()
    rows = _benchmark(settings, progress=not args.json)
    if args.json:
        print(json.dumps({"settings": asdict(settings), "cases": rows}, indent=1))
    else:
        print(_render(rows, settings))
        print(f"\nbenchmark took {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
