"""The only module that speaks to clingo: incremental horizon search over .lp programs.

Each horizon grounds only the new ``step(t)``, ``state(t)`` and ``check(t)`` parts and
asks for a plan by switching on ``query(t)``; learned nogoods survive between
horizons. No clingo symbol leaves this module: plans come back as ``Action`` values
and states as fluent tuples.

A search stops at a ``deadline`` (``time.monotonic()`` seconds) or when a ``cancel`` event
is set from another thread, and the outcome says which (``TIMEOUT``, ``CANCELLED``). Such a
search runs in a child process (``planners/child.py``) that is killed when it does not stop
by itself: clingo looks at the deadline only between ground calls and while solving (the
solve is asynchronous and is cancelled through its handle), and one ground call of a large
instance outlasts any limit. A search without either runs in this process.
"""

from __future__ import annotations

import functools
import logging
import re
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeAlias

import clingo
from clingo import ast

from joinery.errors import ProgramError

from . import child
from .problem import Problem
from .result import Action, Fluent, PlanStatus, State, Term

log = logging.getLogger(__name__)

Part: TypeAlias = tuple[str, Sequence[clingo.Symbol]]
"""A program part to ground: name and parameters."""
_IDENTIFIER = re.compile(r"[a-z_][A-Za-z0-9_']*")
_PARSED: dict[Path, list[ast.AST]] = {}
_GROUND_BATCH = 16
"""Steps grounded per call up to the lower bound (the deadline is checked in between)."""
_MAX_WAIT_S = 1e6
"""Longest single wait on a solve: ``SolveHandle.wait`` returns False at once for timeouts
beyond about 9e9 s (the clock overflows), so a huge deadline is waited for in pieces."""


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
        name, *args = term
        if not isinstance(name, str):
            raise TypeError(f"term {term!r}: a function name must be a string")
        return clingo.Function(name, [to_symbol(a) for a in args])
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
        return Action(step, str(term[0]), tuple(str(a) for a in term[1:]))
    return Action(step, str(term), ())


def _fluent(symbol: clingo.Symbol) -> Fluent:
    term = from_symbol(symbol)
    return tuple(str(a) for a in term) if isinstance(term, tuple) else (str(term),)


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

    def __init__(self, label: str) -> None:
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


def _ground(control: clingo.Control, messages: _Messages, problem: Problem, parts: list[Part]) -> None:
    try:
        control.ground(parts)
    except RuntimeError as exc:
        names = ", ".join(f"{name}({', '.join(str(a) for a in args)})" for name, args in parts)
        detail = "; ".join(messages.errors) or str(exc)
        programs = ", ".join(str(p) for p in problem.programs)
        raise ProgramError(f"{problem.label}: grounding {names} of {programs} failed: {detail}") from exc


def _steps(t: int) -> list[Part]:
    n = clingo.Number(t)
    return [("step", [n]), ("state", [n]), ("check", [n])]


_START: list[Part] = [("base", []), ("state", [clingo.Number(0)]), ("check", [clingo.Number(0)])]


def _stopped(deadline: float | None, cancel: threading.Event | None = None) -> PlanStatus | None:
    """CANCELLED once ``cancel`` is set, TIMEOUT once ``deadline`` has passed, else None."""
    if cancel is not None and cancel.is_set():
        return PlanStatus.CANCELLED
    if deadline is not None and not time.monotonic() < deadline:
        return PlanStatus.TIMEOUT
    return None


def _bounded(search: Callable[..., Outcome], args: tuple[object, ...], deadline: float | None,
             cancel: threading.Event | None) -> Outcome:
    """``search(*args, deadline)``: here without a deadline or cancel event, else in a child
    process that is killed if it has not stopped by itself (``child.run``)."""
    started = time.monotonic()
    stop = _stopped(deadline, cancel)
    if stop is not None:
        return Outcome(stop)
    if deadline is None and cancel is None:
        return search(*args, None)
    answer = child.run(search, args, deadline, cancel)
    return Outcome(answer, seconds=time.monotonic() - started) if isinstance(answer, PlanStatus) else answer


def plan(problem: Problem, deadline: float | None = None, *, cancel: threading.Event | None = None) -> Outcome:
    """Shortest plan with length in ``problem.lower..upper``.

    Stops with TIMEOUT at ``deadline`` (``time.monotonic()`` seconds) and with CANCELLED as
    soon as ``cancel`` is set, in the middle of grounding or solving too.
    """
    return _bounded(_plan, (problem,), deadline, cancel)


def optimise(problem: Problem, horizon: int, extra: Iterable[Term], external: str,
             deadline: float | None = None, *, cancel: threading.Event | None = None) -> Outcome:
    """Best model at a fixed ``horizon`` with ``external(horizon)`` true (weak constraints).

    ``deadline`` and ``cancel`` stop it as in :func:`plan`.
    """
    return _bounded(_optimise, (problem, horizon, tuple(extra), external), deadline, cancel)


def _ground_steps(control: clingo.Control, messages: _Messages, problem: Problem, last: int,
                  deadline: float | None) -> tuple[PlanStatus | None, int]:
    """Ground steps 1..``last`` in batches, checking the deadline before each batch: (TIMEOUT or
    None, the last step grounded)."""
    for first in range(1, last + 1, _GROUND_BATCH):
        stop = _stopped(deadline)
        if stop is not None:
            return stop, first - 1
        _ground(control, messages, problem,
                [p for t in range(first, min(first + _GROUND_BATCH, last + 1)) for p in _steps(t)])
    return None, last


def _plan(problem: Problem, deadline: float | None) -> Outcome:
    """:func:`plan` in this process, stopping at ``deadline`` between ground calls and while solving."""
    started = time.monotonic()
    control, messages = _control(problem)
    _ground(control, messages, problem, _START)
    stop, grounded = _ground_steps(control, messages, problem, max(problem.lower, 0), deadline)
    if stop is not None:
        return Outcome(stop, horizon=grounded, seconds=time.monotonic() - started)
    horizon, tried = grounded, 0
    for s in range(horizon + 1):
        control.assign_external(clingo.Function("within", [clingo.Number(s)]), True)
    while horizon <= problem.upper:
        query = clingo.Function("query", [clingo.Number(horizon)])
        control.assign_external(query, True)
        tried += 1
        found = _solve(control, deadline, stop_at_first=True)
        if isinstance(found, PlanStatus):
            return Outcome(found, horizon=horizon, seconds=time.monotonic() - started, horizons_tried=tried)
        if found is not None:
            actions, final = _read(found)
            seconds = time.monotonic() - started
            log.debug("%s: plan of %d steps after %d horizon(s) in %.4f s", problem.label, horizon, tried, seconds)
            return Outcome(PlanStatus.SOLVED, actions, final, horizon, seconds, tried)
        control.release_external(query)
        horizon += 1
        if horizon <= problem.upper:
            stop = _stopped(deadline)
            if stop is not None:
                return Outcome(stop, horizon=horizon - 1, seconds=time.monotonic() - started, horizons_tried=tried)
            _ground(control, messages, problem, _steps(horizon))
            control.assign_external(clingo.Function("within", [clingo.Number(horizon)]), True)
    return Outcome(PlanStatus.UNSATISFIABLE, horizon=problem.upper, seconds=time.monotonic() - started,
                   horizons_tried=tried)


def _optimise(problem: Problem, horizon: int, extra: tuple[Term, ...], external: str,
              deadline: float | None) -> Outcome:
    """:func:`optimise` in this process, stopping at ``deadline`` as :func:`_plan` does."""
    started = time.monotonic()
    control, messages = _control(problem, extra)
    _ground(control, messages, problem, _START)
    stop, _ = _ground_steps(control, messages, problem, horizon, deadline)
    if stop is not None:
        return Outcome(stop, seconds=time.monotonic() - started)
    for s in range(horizon + 1):
        control.assign_external(clingo.Function("within", [clingo.Number(s)]), True)
    control.assign_external(clingo.Function(external, [clingo.Number(horizon)]), True)
    found = _solve(control, deadline, stop_at_first=False)
    if isinstance(found, PlanStatus):
        return Outcome(found, seconds=time.monotonic() - started, horizons_tried=1)
    if found is None:
        return Outcome(PlanStatus.UNSATISFIABLE, seconds=time.monotonic() - started, horizons_tried=1)
    actions, final = _read(found)
    return Outcome(PlanStatus.SOLVED, actions, final, horizon, time.monotonic() - started, 1)


def _solve(control: clingo.Control, deadline: float | None,
           stop_at_first: bool) -> list[clingo.Symbol] | PlanStatus | None:
    """Shown symbols of the first model (``stop_at_first``) or of the last (the best when
    optimising); None when unsatisfiable; TIMEOUT when the deadline stopped the solve."""
    found: list[clingo.Symbol] = []

    def keep(model: clingo.Model) -> bool:
        found[:] = model.symbols(shown=True)
        return not stop_at_first

    if deadline is None:
        result = control.solve(on_model=keep)
    else:
        with control.solve(on_model=keep, async_=True) as handle:
            if not _wait(handle, deadline):
                handle.cancel()
                return PlanStatus.TIMEOUT
            result = handle.get()
    return found if result.satisfiable else None


def _wait(handle: clingo.SolveHandle, deadline: float) -> bool:
    """Wait for a running solve until ``deadline``, in pieces of at most ``_MAX_WAIT_S``: whether it finished."""
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return handle.wait(0)
        if handle.wait(min(left, _MAX_WAIT_S)):
            return True


def _read(symbols: list[clingo.Symbol]) -> tuple[tuple[Action, ...], State]:
    actions: list[Action] = []
    final: set[Fluent] = set()
    for symbol in symbols:
        if symbol.name == "occurs" and len(symbol.arguments) == 2:
            actions.append(_action(symbol.arguments[0], symbol.arguments[1].number))
        elif symbol.name == "final" and len(symbol.arguments) == 2:
            final.add(_fluent(symbol.arguments[0]))
    actions.sort(key=lambda a: a.step)
    return tuple(actions), frozenset(final)

