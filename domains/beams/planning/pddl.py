"""The coarse beam task as PDDL, for outside planners: domain ``coarse.pddl`` and one problem.

The problem is the whole coarse task, from the initial state to the full goal. Its
facts are those of the ASP instance (``facts.coarse_facts``) without ``distance/3``
(read only by the ASP remaining-work bound), with ``next_to`` replaced by the statics
the ASP programs derive in their base part (``adjacent``, ``is_capped_by``,
``threaded_only``), and with ``hand_empty`` for a robot that holds nothing. Planners
fold case, so every object gets a valid, unique lower-case PDDL name and
``coarse_actions`` maps a PDDL plan back onto the task's names.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeGuard

from joinery.domains.beams.planning import facts
from joinery.domains.robot.fluents import held_thing
from joinery.errors import JoineryError
from joinery.planners.result import Action, Fluent, Term

from .locations import ASSEMBLY_AREA

if TYPE_CHECKING:
    from .task import BeamTask

log = logging.getLogger(__name__)

DOMAIN = Path(__file__).resolve().with_name("coarse.pddl")
DOMAIN_NAME = "beams-coarse"
CONSTANTS = frozenset({ASSEMBLY_AREA})
"""Objects the domain file declares itself."""
OBJECT_TYPES = ("robot", "place", "beam", "peg")
"""Instance facts that declare typed objects rather than static facts."""
NOT_EXPORTED = frozenset({"distance", "next_to"})
"""Instance facts the domain does not read (``next_to`` comes as ``adjacent``)."""
_VALID = re.compile(r"[a-z][a-z0-9_-]*")
_INVALID = re.compile(r"[^a-z0-9_-]")


def pddl_names(names: Iterable[str]) -> dict[str, str]:
    """A valid, unique lower-case PDDL name for each name; names already valid are kept."""
    names = list(dict.fromkeys(names))
    out = {n: n for n in names if _VALID.fullmatch(n)}
    taken = set(out.values())
    for name in names:
        if name in out:
            continue
        base = _INVALID.sub("_", name.lower())
        if not base[:1].isalpha():
            base = f"o_{base}"
        candidate, n = base, 1
        while candidate in taken:
            n += 1
            candidate = f"{base}_{n}"
        out[name] = candidate
        taken.add(candidate)
    return out


def base_statics(instance: Sequence[Fluent]) -> list[Fluent]:
    """What robot/coarse.lp and sequencing.lp derive from the instance in ``#program base``."""
    into = [f[1:] for f in instance if f[0] == "fits_into"]
    through = [f[1:] for f in instance if f[0] == "fits_through"]
    out: list[Fluent] = [("adjacent", *f[1:]) for f in instance if f[0] == "next_to"]
    out += [("adjacent", f[2], f[1]) for f in instance if f[0] == "next_to"]
    out += [("is_capped_by", b1, b2, b3) for b1, b2 in into for c, b3 in into if c == b1 and b2 != b3]
    has_fit = {b for pair in into for b in pair} | {m for m, _ in through}
    out += [("threaded_only", f) for f in dict.fromkeys(f for _, f in through) if f not in has_fit]
    return out


def _objects(instance: Sequence[Fluent]) -> dict[str, list[str]]:
    """Task objects by PDDL type, in instance order."""
    typed: dict[str, list[str]] = {t: [] for t in OBJECT_TYPES}
    for fact in instance:
        if fact[0] in typed:
            typed[fact[0]].append(fact[1])
    return typed


def _named(fact: Term) -> TypeGuard[Fluent]:
    """A fact whose arguments are all names (every coarse fact but ``distance/3``)."""
    return isinstance(fact, tuple) and all(isinstance(a, str) for a in fact)


def _instance(task: BeamTask) -> list[Fluent]:
    """The coarse instance facts a PDDL problem can state (no integers)."""
    return [f for f in facts.coarse_facts(task.assembly) if _named(f)]


def _names(instance: Sequence[Fluent]) -> dict[str, str]:
    return pddl_names(o for objs in _objects(instance).values() for o in objs)


def _atom(fluent: Fluent, names: dict[str, str]) -> str:
    return f"({' '.join([fluent[0], *(names[a] for a in fluent[1:])])})"


def problem_text(task: BeamTask) -> str:
    """The PDDL problem of the whole coarse task: initial state to the full goal."""
    instance = _instance(task)
    names = _names(instance)
    declared = [f"    {' '.join(names[o] for o in objs if o not in CONSTANTS)} - {kind}"
                for kind, objs in _objects(instance).items() if any(o not in CONSTANTS for o in objs)]
    static = [f for f in instance if f[0] not in OBJECT_TYPES and f[0] not in NOT_EXPORTED] + base_statics(instance)
    initial = sorted(task.coarse_initial())
    initial += [("hand_empty", r) for r in _objects(instance)["robot"] if held_thing(initial, r) is None]
    goal = [_atom(f, names) for f in task.full_goal()]
    lines = [f"; {task.name}: the whole coarse task, initial state to full goal (domains/beams/planning/pddl.py)",
             f"(define (problem {pddl_names([task.name])[task.name]})",
             f"  (:domain {DOMAIN_NAME})",
             "  (:objects", *declared, "  )",
             "  (:init", *(f"    {_atom(f, names)}" for f in static + initial), "  )",
             "  (:goal (and", *(f"    {a}" for a in goal), "  )))", ""]
    return "\n".join(lines)


def write_pddl(task: BeamTask, directory: str | Path) -> list[Path]:
    """Write ``domain.pddl`` and ``<assembly name>.pddl`` into ``directory``; return both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    domain, problem = directory / "domain.pddl", directory / f"{task.name}.pddl"
    domain.write_text(DOMAIN.read_text())
    problem.write_text(problem_text(task))
    log.info("%s: wrote PDDL domain %s and problem %s", task.name, domain, problem)
    return [domain, problem]


def coarse_actions(task: BeamTask, plan: Sequence[Action]) -> tuple[Action, ...]:
    """A plan over the PDDL names, renamed back to the task's objects."""
    back = {p: o for o, p in _names(_instance(task)).items()}
    renamed = []
    for action in plan:
        unknown = [a for a in action.args if a not in back]
        if unknown:
            raise JoineryError(f"{task.name}: PDDL plan step {action.step} {action} names unknown objects {unknown}")
        renamed.append(Action(action.step, action.name, tuple(back[a] for a in action.args)))
    return tuple(renamed)
