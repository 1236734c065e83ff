"""The ``joinery`` command line."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Sequence

from joinery.errors import InputError, JoineryError

log = logging.getLogger(__name__)

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT, EXIT_FAILURE = 0, 1, 2, 3


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="joinery", description=__doc__)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)")
    commands = parser.add_subparsers(dest="command", required=True)
    plan = commands.add_parser("plan", help="plan an assembly in three ASP layers")
    plan.add_argument("assembly", help="assembly XML file")
    plan.add_argument("--beams", required=True, help="beam-set XML file")
    plan.add_argument("--layers", type=int, choices=(2, 3), default=3,
                      help="3: abstract, coarse, fine (default); 2: the REBA baseline without the abstract layer")
    plan.add_argument("--no-prune", action="store_true", help="switch the location-pruning heuristic off")
    plan.add_argument("--time-limit", type=float, default=None, metavar="S", help="give up after S seconds")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument("--pddl", metavar="DIR", help="also write the coarse task as PDDL domain and problem to DIR")
    return parser


def _plan(args: argparse.Namespace) -> int:
    from domains.beams.task import BeamTask
    from planners.pipeline import PlanOptions, plan_task
    from planners.result import PlanStatus

    from .tables import render

    task = BeamTask.load(args.assembly, args.beams)  # input warnings go to the log (stderr)
    if args.pddl:
        from domains.beams.pddl import write_pddl

        for path in write_pddl(task, args.pddl):
            print(f"wrote {path}", file=sys.stderr)
    result = plan_task(task, PlanOptions(layers=args.layers, prune=not args.no_prune, time_limit=args.time_limit))
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        print(render(task.name, result))
    return EXIT_OK if result.status is PlanStatus.SOLVED else EXIT_NO_PLAN


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    try:
        return {"plan": _plan}[args.command](args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except JoineryError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
