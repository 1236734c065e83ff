"""The only module that speaks to clingo: incremental horizon search over .lp programs.

Each horizon grounds only the new ``step(t)``, ``state(t)`` and ``check(t)`` parts and
asks for a plan by switching on ``query(t)``; learned nogoods survive between
horizons. No clingo symbol leaves this module: plans come back as ``Action`` values
and states as fluent tuples.
"""

from __future__ import annotations

import functools
import logging
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Union

import clingo
from clingo import ast

from joinery.errors import ProgramError

from .problem import Problem
from .result import Action, Fluent, PlanStatus, State

log = logging.getLogger(__name__)

Term = Union[str, int, tuple]
_IDENTIFIER = re.compile(r"[a-z_][A-Za-z0-9_']*")
_PARSED: dict[Path, list[ast.AST]] = {}
_GROUND_BATCH = 16
"""Steps grounded per call up to the lower bound (the deadline is checked in between)."""


@dataclass(frozen=True)
class Outcome:
    """What one horizon search found."""

    status: PlanStatus
    actions: tuple[Action, ...] = ()
    final: State = frozenset()
    horizon: int = 0
    seconds: float = 0.0
    horizons_tried: int = 0


@functools.lru_cache(maxsize=1 << 16)
def to_symbol(term: Term) -> clingo.Symbol:
    """Python term → clingo symbol: tuples are functions, identifiers constants, else strings."""
    if isinstance(term, tuple):
        return clingo.Function(term[0], [to_symbol(a) for a in term[1:]])
    if isinstance(term, int):
        return clingo.Number(term)
    if _IDENTIFIER.fullmatch(term):
        return clingo.Function(term)
    return clingo.String(term)


def from_symbol(symbol: clingo.Symbol) -> Term:
    if symbol.type is clingo.SymbolType.Number:
        return symbol.number
    if symbol.type is clingo.SymbolType.String:
        return symbol.string
    if not symbol.arguments:
        return symbol.name
    return (symbol.name, *(from_symbol(a) for a in symbol.arguments))


def _action(symbol: clingo.Symbol, step: int) -> Action:
    term = from_symbol(symbol)
    if isinstance(term, tuple):
        return Action(step, term[0], tuple(str(a) for a in term[1:]))
    return Action(step, str(term), ())


def _statements(path: Path) -> list[ast.AST]:
    """The program's parsed statements, parsed once per process."""
    if path not in _PARSED:
        try:
            text = path.read_text()
        except OSError as exc:
            raise ProgramError(f"{path}: cannot read ASP program ({exc.strerror})") from exc
        statements: list[ast.AST] = []
        messages: list[str] = []
        try:
            ast.parse_string(text, statements.append, logger=lambda code, msg: messages.append(msg.strip()))
        except RuntimeError as exc:
            raise ProgramError(f"{path}: cannot parse ASP program: {'; '.join(messages) or exc}") from exc
        _PARSED[path] = statements
    return _PARSED[path]


class _Messages:
    """Collects clingo's messages: warnings go to logging, errors name the program."""

    def __init__(self, label: str):
        self.label = label
        self.errors: list[str] = []

    def __call__(self, code: clingo.MessageCode, message: str) -> None:
        if code is clingo.MessageCode.RuntimeError or "error" in message:
            self.errors.append(message.strip())
        else:
            log.warning("%s: clingo: %s", self.label, message.strip())


def _control(problem: Problem, extra: Iterable[Term] = ()) -> tuple[clingo.Control, _Messages]:
    messages = _Messages(problem.label)
    control = clingo.Control(["--warn=none" if not log.isEnabledFor(logging.DEBUG) else "--warn=all"],
                             logger=messages, message_limit=20)
    with ast.ProgramBuilder(control) as builder:
        for path in problem.programs:
            for statement in _statements(path):
                builder.add(statement)
    with control.backend() as backend:
        for term in (*problem.facts, *(("init", f) for f in problem.initial),
                     *(("goal", f) for f in problem.goal), *extra,
                     *(("step_index", s) for s in range(problem.upper + 1))):
            backend.add_rule([backend.add_atom(to_symbol(term))])
    return control, messages


def _ground(control: clingo.Control, messages: _Messages, problem: Problem, parts: list) -> None:
    try:
        control.ground(parts)
    except RuntimeError as exc:
        names = ", ".join(f"{name}({', '.join(str(a) for a in args)})" for name, args in parts)
        detail = "; ".join(messages.errors) or str(exc)
        programs = ", ".join(str(p) for p in problem.programs)
        raise ProgramError(f"{problem.label}: grounding {names} of {programs} failed: {detail}") from exc


def _steps(t: int) -> list:
    n = clingo.Number(t)
    return [("step", [n]), ("state", [n]), ("check", [n])]


def plan(problem: Problem, deadline: float | None = None) -> Outcome:
    """Shortest plan with length in ``problem.lower..upper``; stop at ``deadline`` (monotonic)."""
    started = time.monotonic()
    control, messages = _control(problem)
    _ground(control, messages, problem, [("base", []), ("state", [clingo.Number(0)]), ("check", [clingo.Number(0)])])
    lower = max(problem.lower, 0)
    for first in range(1, lower + 1, _GROUND_BATCH):  # grounding cannot be interrupted: batch it
        if deadline is not None and time.monotonic() > deadline:
            return Outcome(PlanStatus.TIMEOUT, horizon=first - 1, seconds=time.monotonic() - started)
        _ground(control, messages, problem,
                [p for t in range(first, min(first + _GROUND_BATCH, lower + 1)) for p in _steps(t)])
    horizon, tried = lower, 0
    for s in range(horizon + 1):
        control.assign_external(clingo.Function("within", [clingo.Number(s)]), True)
    while horizon <= problem.upper:
        query = clingo.Function("query", [clingo.Number(horizon)])
        control.assign_external(query, True)
        tried += 1
        found = _solve(control, deadline)
        if found is None:
            return Outcome(PlanStatus.TIMEOUT, horizon=horizon, seconds=time.monotonic() - started, horizons_tried=tried)
        if found is not False:
            actions, final = _read(found)
            seconds = time.monotonic() - started
            log.debug("%s: plan of %d steps after %d horizon(s) in %.4f s", problem.label, horizon, tried, seconds)
            return Outcome(PlanStatus.SOLVED, actions, final, horizon, seconds, tried)
        control.release_external(query)
        horizon += 1
        if horizon <= problem.upper:
            _ground(control, messages, problem, _steps(horizon))
            control.assign_external(clingo.Function("within", [clingo.Number(horizon)]), True)
    return Outcome(PlanStatus.UNSATISFIABLE, horizon=problem.upper, seconds=time.monotonic() - started, horizons_tried=tried)


def optimise(problem: Problem, horizon: int, extra: Iterable[Term], external: str,
             deadline: float | None = None) -> Outcome:
    """Best model at a fixed ``horizon`` with ``external(horizon)`` true (weak constraints)."""
    started = time.monotonic()
    control, messages = _control(problem, extra)
    parts = [("base", []), ("state", [clingo.Number(0)]), ("check", [clingo.Number(0)])]
    parts += [p for t in range(1, horizon + 1) for p in _steps(t)]
    _ground(control, messages, problem, parts)
    for s in range(horizon + 1):
        control.assign_external(clingo.Function("within", [clingo.Number(s)]), True)
    control.assign_external(clingo.Function(external, [clingo.Number(horizon)]), True)
    best: list[clingo.Symbol] = []

    def keep(model: clingo.Model) -> None:
        best[:] = model.symbols(shown=True)

    with control.solve(on_model=keep, async_=True) as handle:
        if not handle.wait(_remaining(deadline)):
            handle.cancel()
            return Outcome(PlanStatus.TIMEOUT, seconds=time.monotonic() - started)
        result = handle.get()
    if not result.satisfiable:
        return Outcome(PlanStatus.UNSATISFIABLE, seconds=time.monotonic() - started)
    actions, final = _read(best)
    return Outcome(PlanStatus.SOLVED, actions, final, horizon, time.monotonic() - started, 1)


def _remaining(deadline: float | None) -> float | None:
    return None if deadline is None else max(0.0, deadline - time.monotonic())


def _solve(control: clingo.Control, deadline: float | None) -> list[clingo.Symbol] | bool | None:
    """Symbols of the first model, False when unsatisfiable, None on timeout."""
    found: list[clingo.Symbol] = []

    def keep(model: clingo.Model) -> bool:
        found[:] = model.symbols(shown=True)
        return False

    if deadline is None:
        result = control.solve(on_model=keep)
    else:
        with control.solve(on_model=keep, async_=True) as handle:
            if not handle.wait(_remaining(deadline)):
                handle.cancel()
                return None
            result = handle.get()
    if result.satisfiable:
        return found
    return False


def _read(symbols: list[clingo.Symbol]) -> tuple[tuple[Action, ...], State]:
    actions, final = [], set()
    for symbol in symbols:
        if symbol.name == "occurs" and len(symbol.arguments) == 2:
            actions.append(_action(symbol.arguments[0], symbol.arguments[1].number))
        elif symbol.name == "final" and len(symbol.arguments) == 2:
            term = from_symbol(symbol.arguments[0])
            final.add(term if isinstance(term, tuple) else (term,))
    actions.sort(key=lambda a: a.step)
    return tuple(actions), frozenset(final)  # type: ignore[arg-type]

