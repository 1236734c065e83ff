"""The ``joinery`` command line."""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import traceback
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from joinery.errors import ConfigError, InputError, JoineryError

from .cluster import ClusterOptions
from .cluster import add_arguments as add_cluster_arguments
from .signals import Terminated, exit_status, stop_on_sigterm
from .streams import ReaderGone

if TYPE_CHECKING:
    from joinery.plugins import PluginHost

    from .config import TaskConfig

log = logging.getLogger(__name__)

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT, EXIT_FAILURE = 0, 1, 2, 3
"""Every command: 0 done, 1 no plan / incomplete, 2 bad input, 3 an internal or plugin failure, 130 Ctrl-C,
143 SIGTERM (``executive.signals``)."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="joinery", description=__doc__)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    verbosity = argparse.ArgumentParser(add_help=False)  # -v before or after the command
    verbosity.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                           help="log more (-v info, -vv debug)")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)")
    subparsers = parser.add_subparsers(dest="command", required=True)

    def command(name: str, **options: Any) -> argparse.ArgumentParser:
        return subparsers.add_parser(name, parents=[verbosity], **options)

    plan = command("plan", help="plan a task in its ASP layers, from its initial state",
                               description="Plan a task file (TASK.yaml, any domain) or an assembly (ASSEMBLY.xml "
                                           "--beams BEAMSET.xml) from the task's initial state: nothing is observed "
                                           "(a run plans from what it observes). Exit 0: solved, 1: no plan or the "
                                           "time limit, 2: bad input, 3: a plugin or internal failure.")
    _task_arguments(plan)
    plan.add_argument("--layers", type=int, choices=(2, 3),
                      help="3: abstract, coarse, fine (default); 2: the REBA baseline without the abstract layer "
                           "(default: the task file's planner settings)")
    plan.add_argument("--no-prune", action="store_true", help="switch the location-pruning heuristic off")

    def seconds(text: str) -> float:
        """A time limit: a number of seconds above 0, or inf for none (0, negatives and nan are refused)."""
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of seconds, found {text!r}") from None
        if not value > 0:  # NaN too
            raise argparse.ArgumentTypeError(f"must be more than 0 seconds (inf: no limit), found {text!r}")
        return value

    plan.add_argument("--time-limit", type=seconds, metavar="S",
                      help="give up after S seconds (inf: no limit; default: none for an assembly, the task "
                           "file's planner.time_limit for a task file)")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument("--pddl", metavar="DIR", help="also write the coarse task as PDDL domain and problem to DIR")

    run = command("run", help="plan and build an assembly in simulation",
                              description="Run a task file (TASK.yaml), or an assembly (ASSEMBLY.xml --beams "
                                          "BEAMSET.xml) with the default settings. Exit 0: complete, "
                                          "1: incomplete, 2: bad input, 3: the run failed with an error.")
    _task_arguments(run)
    run.add_argument("--out", metavar="DIR", help="write the run record to DIR (default: the task's output)")
    run.add_argument("--seed", type=int, help="random seed of the world and the faults")
    run.add_argument("--gui", action="store_true", help="open the pybullet GUI")
    _fault_arguments(run)

    sweep = command("sweep", help="run a task once per seed on Ray, resumably",
                                description="Run one episode of TASK per seed as a Ray task: a local Ray on "
                                            "this machine's cores, or the cluster at --address. Each episode's "
                                            "record goes to DIR/seed_N/; DIR/manifest.json says where each seed "
                                            "stands (--resume runs the seeds not ended); DIR/sweep.json holds the "
                                            "figures. Exit 0: every episode complete, 1: some incomplete, 2: bad "
                                            "input, 3: some episode failed, 130: Ctrl-C.")
    _task_arguments(sweep)
    sweep.add_argument("--seeds", metavar="SEEDS", help="seeds to run: 0-99, 7 or 0-9,20,30-39 (to resume: "
                                                         "the sweep's, unless more are given)")
    _fault_arguments(sweep)
    add_cluster_arguments(sweep, "a local Ray on this machine's cores, one episode per core")
    sweep.add_argument("--out", metavar="DIR", help="the sweep's directory (default runs/sweep-TASK)")
    sweep.add_argument("--resume", action="store_true", help="continue the sweep in DIR: run the seeds that are "
                                                             "pending, were running when it stopped, or failed")
    sweep.add_argument("--gif", action="store_true", help="record each episode's GIF (off: the task file's gif "
                                                          "setting is ignored)")

    tree = command("tree", help="print the behaviour tree of a task")
    _task_arguments(tree)

    scan = command("scan", help="perceive a synthetic object: pSDF surface, keypoints, frames",
                               description="Render noisy D415 views of an instance of CLASS, fuse them into a "
                                           "pSDF surface with per-point uncertainty, detect and triangulate its "
                                           "keypoints; write cloud.ply, keypoints.json, uncertainty.png and "
                                           "keypoints.png. Exit 0, 2 on bad input, 3 when perception fails.")
    scan.add_argument("object_class", metavar="CLASS", help="screwdriver, cup, hammer, spoon, brush or dustpan")
    scan.add_argument("--instance", type=int, default=1000, metavar="K",
                      help="instance of the family (default 1000, held out from keypoint training)")
    scan.add_argument("--views", type=int, default=4, metavar="N", help="number of views, 2 to 24 (default 4)")
    scan.add_argument("--seed", type=int, default=0, metavar="S", help="pose, camera and noise seed (>= 0)")
    scan.add_argument("--out", metavar="DIR", help="output directory: empty, new or an earlier scan's "
                                                   "(default runs/scan-CLASS-K)")
    scan.add_argument("--model", metavar="PATH", help="keypoint model file (default: the trained model for "
                                                      "CLASS, trained first when missing)")

    grasp = command("grasp", help="plan a task grasp on a perceived object and lift it in simulation",
                                description="Scan an instance of CLASS, plan a grasp for TASK on the scan "
                                            "(Algorithm 1, Eq. 4-8), execute it in pybullet (approach 10 cm, "
                                            "close, lift 10 cm, hold 10 s); write heatmap.png and grasp.json "
                                            "(the grasp and the lift result). Exit 0 when the grasp held, 1 "
                                            "when it did not, 2 on bad input, 3 when planning fails.")
    grasp.add_argument("object_class", metavar="CLASS", help="screwdriver, cup, hammer, spoon, brush or dustpan")
    grasp.add_argument("--task", required=True, help="baseline, stability, handover or tool_use")
    grasp.add_argument("--instance", type=int, default=1000, metavar="K", help="instance (default 1000, held out)")
    grasp.add_argument("--seed", type=int, default=0, metavar="S", help="pose, camera, noise and sampling seed (>= 0)")
    grasp.add_argument("--hand", default="panda", help="panda (default), three_finger or a hand YAML file")
    grasp.add_argument("--transfer-from", metavar="CLASS", help="use this class's task model (e.g. screwdriver)")
    grasp.add_argument("--out", metavar="DIR", help="output directory: empty, new or an earlier grasp's "
                                                    "(default runs/grasp-CLASS-TASK-K)")
    grasp.add_argument("--model", metavar="PATH", help="keypoint model file (default: the class's trained model)")

    train = command("train-keypoints", help="train the keypoint networks of object classes",
                                description="Train, save and evaluate (on held-out instances) the keypoint "
                                            "network of each CLASS. Exit 0, 2 on bad input.")
    train.add_argument("classes", nargs="+", metavar="CLASS", help="screwdriver, cup, hammer, spoon, brush or dustpan")
    train.add_argument("--seed", type=int, default=0, metavar="S", help="training seed (>= 0, default 0)")
    train.add_argument("--steps", type=int, metavar="N", help="Adam steps (>= 1; default: the settings' 1500)")
    train.add_argument("--out", metavar="DIR", help="models directory (default: $JOINERY_MODELS or "
                                                    "~/.cache/joinery/keypoints)")
    train.add_argument("--eval-instances", type=int, default=10, metavar="M",
                       help="held-out instances to evaluate on (>= 1, default 10)")
    train.add_argument("--eval-views", type=int, default=4, metavar="V",
                       help="full images of each held-out instance (>= 1, default 4)")

    skills = command("skills", help="list the installed skills and the plugins that failed to load",
                                 description="Exit 0, or 3 when a plugin failed to load.")
    skills.add_argument("--json", action="store_true", help="print one JSON object")

    domains = command("domains", help="list the installed task domains and the plugins that failed to load",
                                  description="Exit 0, or 3 when a plugin failed to load.")
    domains.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("joinery")
    except PackageNotFoundError:
        return "(not installed)"


def _task_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("task", metavar="TASK", help="task file (.yaml) or assembly file (.xml, needs --beams)")
    parser.add_argument("--beams", help="beam-set XML file (only with an assembly file)")


def _fault_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--faults", nargs="+", action="extend", default=[], metavar="SKILL=P",
                        help="make actions of SKILL fail with probability P (0..1)")


def _task_config(args: argparse.Namespace) -> TaskConfig:
    """The task named on the command line, with its overrides (``ConfigError`` on bad input)."""
    from .config import Overrides, load_task, parse_faults, task_for

    faults = getattr(args, "faults", [])
    out = getattr(args, "out", None)
    overrides = Overrides(out=Path(out) if out else None, seed=getattr(args, "seed", None),
                          gui=True if getattr(args, "gui", False) else None,
                          faults=parse_faults(faults) if faults else None)
    path = Path(args.task)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        if args.beams:
            raise ConfigError(str(path), ["--beams is for an assembly file; a task file names its beam set "
                                          "(key beams)"])
        return load_task(path, overrides)
    if suffix == ".xml":
        if not args.beams:
            raise ConfigError(str(path), ["an assembly file needs --beams BEAMSET.xml"])
        config = task_for("beams", {"assembly": str(path), "beams": str(args.beams)}, Path.cwd())
        return config.with_overrides(overrides)
    raise ConfigError(str(path), ["expected a task file (.yaml) or an assembly file (.xml), "
                                  f"found {suffix or 'no suffix'}"])


def _progress(text: str) -> None:
    print(text, flush=True)


def _run(args: argparse.Namespace) -> int:
    config = _task_config(args)
    from .run import run_task  # the simulation stack loads only when a run starts

    summary = run_task(config, progress=_progress)
    data = summary.as_dict()
    print(f"{config.name}: {data['status']}, {data['completion']:.0%} complete; record in {config.output}")
    width = max(map(len, data))
    for key, value in data.items():
        print(f"  {key:<{width}}  {value}")
    if data["status"] not in ("complete", "incomplete"):
        print(f"error: {config.name} ended in error: {data['reason']}", file=sys.stderr)
    return {"complete": EXIT_OK, "incomplete": EXIT_NO_PLAN}.get(data["status"], EXIT_FAILURE)


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import SweepRequest, parse_seeds, run_sweep

    seeds = parse_seeds(args.seeds) if args.seeds else None
    cluster = ClusterOptions.of(args)
    config = _task_config(args)
    config = replace(config, simulation=replace(config.simulation, gif=args.gif))
    out = Path(args.out) if args.out else Path("runs") / f"sweep-{config.name}"
    figures = run_sweep(SweepRequest(config=config, out=out, seeds=seeds, resume=args.resume, cluster=cluster))
    from .aggregate import render

    print(render(config.name, figures))
    print(f"records in {out}/seed_N, figures in {out}/sweep.json")
    if figures["states"]["failed"] or figures["states"]["error"]:
        return EXIT_FAILURE
    return EXIT_OK if figures["complete"] == figures["seeds"] else EXIT_NO_PLAN


def _tree(args: argparse.Namespace) -> int:
    config = _task_config(args)
    import py_trees

    from .tree import build_tree

    print(py_trees.display.unicode_tree(build_tree(config).root, show_status=False))
    return EXIT_OK


def _listing(host: PluginHost[Any], kind: str, as_json: bool) -> int:
    """Print what a plugin host registered (and the plugins that failed to load)."""
    listing = host.listing()
    if as_json:
        print(json.dumps({f"{kind}s": listing, "load_errors": host.load_errors}))
    else:
        columns = list(listing[0]) if listing else [kind, "plugin", "distribution"]
        rows = [tuple(columns)] + [tuple(e[c] for c in columns) for e in listing]
        widths = [max(len(row[i]) for row in rows) for i in range(len(columns))]
        for row in rows:
            print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
        if not listing:
            print(f"(no {kind}s installed)")
        for message in host.load_errors:
            print(f"error: {message}", file=sys.stderr)
    return EXIT_FAILURE if host.load_errors else EXIT_OK


def _skills(args: argparse.Namespace) -> int:
    from joinery.skills.registry import SkillRegistry

    return _listing(SkillRegistry.discover(), "skill", args.json)


def _domains(args: argparse.Namespace) -> int:
    from joinery.domains.registry import DomainRegistry

    return _listing(DomainRegistry.discover(), "domain", args.json)


def _plan(args: argparse.Namespace) -> int:
    from joinery.domains.api import PddlExport
    from joinery.planners.pipeline import PlanOptions, plan_task
    from joinery.planners.result import PlanStatus

    from .config import task_for
    from .tables import render

    pddl = Path(args.pddl) if args.pddl else None
    if pddl is not None:  # before any work: a directory, or one that can be made
        existing = next(p for p in (pddl, *pddl.parents) if p.exists())
        if not existing.is_dir():
            raise InputError(str(pddl), [f"--pddl {pddl}: " + ("exists and is not a directory" if existing == pddl
                                                               else f"cannot be created: {existing} is a file")])
        if not os.access(existing, os.W_OK | os.X_OK):
            raise InputError(str(pddl), [f"--pddl {pddl}: cannot be written: no permission to write in {existing}"])
    if Path(args.task).suffix.lower() == ".xml" and args.beams:
        section = {"assembly": args.task, "beams": args.beams}  # planning observes nothing: no camera is checked
        config, planner = task_for("beams", section, Path.cwd()), PlanOptions()
    else:  # a task file as a run reads it (or the refusal of a bad command line)
        config = _task_config(args)
        planner = config.planner
    given = {"layers": args.layers, "time_limit": args.time_limit, "prune": False if args.no_prune else None}
    options = replace(planner, **{key: value for key, value in given.items() if value is not None})
    task = config.load()
    if pddl is not None:
        if not isinstance(task, PddlExport):
            raise InputError("command line", [f"--pddl {pddl}: domain {config.domain} cannot write PDDL"])
        try:
            written = task.write_pddl(pddl)
        except OSError as exc:
            problem = f"--pddl {pddl}: cannot write {exc.filename or pddl}: {exc.strerror}"
            raise InputError(str(pddl), [problem]) from exc
        for path in written:
            print(f"wrote {path}", file=sys.stderr)
    planning = task.planning  # before any observation: what the task knows when it is loaded
    result = plan_task(planning, options)
    if args.json:
        print(json.dumps({"task": config.name, "domain": config.domain, "start": "initial", **result.as_dict()}))
    else:
        print(render(config.name, result))
        print(f"\nplanned from the initial state of {planning.name} (domain {config.domain}), before any "
              "observation: a run plans from what it observes")
    return EXIT_OK if result.status is PlanStatus.SOLVED else EXIT_NO_PLAN


def _scan(args: argparse.Namespace) -> int:
    from .perceive import scan_command  # the perception stack loads only for these commands

    return scan_command(args)


def _grasp(args: argparse.Namespace) -> int:
    from .perceive import grasp_command

    return grasp_command(args)


def _train_keypoints(args: argparse.Namespace) -> int:
    from .perceive import train_command

    return train_command(args)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; SIGTERM is taken as Ctrl-C, and a reader that goes away stops no work."""
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = ReaderGone(sys.stdout), ReaderGone(sys.stderr)
    stop_on_sigterm()
    try:
        return _main(argv)
    finally:
        sys.stdout.flush()
        sys.stdout, sys.stderr = streams


def _main(argv: Sequence[str] | None) -> int:
    args = _parser().parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger().setLevel(level)
    commands = {"plan": _plan, "run": _run, "sweep": _sweep, "tree": _tree, "skills": _skills, "domains": _domains,
                "scan": _scan, "grasp": _grasp, "train-keypoints": _train_keypoints}
    try:
        return commands[args.command](args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except JoineryError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt as stop:
        print("terminated (SIGTERM)" if isinstance(stop, Terminated) else "interrupted", file=sys.stderr)
        return exit_status(stop)
    except Exception as exc:  # a bug: say what and where, the traceback only when asked for (-v)
        if args.verbose:
            traceback.print_exc()
        print(f"internal error in joinery {args.command}: {type(exc).__name__}: {exc}"
              + ("" if args.verbose else " (run with -v for the traceback)"), file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
