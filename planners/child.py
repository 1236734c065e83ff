"""Solver searches in a child process, so that a deadline or a cancel event stops them on time.

clingo cannot interrupt a ground call (``Control.interrupt`` stops solving only), and one
ground call of a large instance runs for seconds or minutes. ``run`` therefore hands a search
to a child Python process: the child runs it with the deadline, as ``solver`` does in-process,
and answers; the parent waits for the answer until the deadline plus ``GRACE_S`` and kills
the child once that has passed or the cancel event is set. A child that answered serves the
next search (there is one per search running at once); a killed one takes its memory with it.

A child never outlives its parent: a thread of the child looks at its parent every
``_WATCH_S`` and ends the child once the parent has gone, however it went (clingo lets go of
Python's lock while it grounds and solves, so the thread runs then too; Linux's
``PR_SET_PDEATHSIG`` would follow the *thread* that started the child, and the executive plans
in threads that end). A child also exits when its input ends. Ctrl-C and SIGTERM are the
parent's to handle. A child shares nothing
with its parent: a fresh interpreter (exec, never a bare fork of a process that may hold a
physics client), requests and answers on pipes, its stderr in a temporary file that names
what went wrong if it dies. Its log records come back with each answer.
"""

from __future__ import annotations

import atexit
import logging
import math
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from typing import IO, Any, TypeVar, cast

from joinery.errors import JoineryError

from .result import PlanStatus

log = logging.getLogger(__name__)

T = TypeVar("T")

GRACE_S = 0.25
"""How long past the deadline a child's own answer (TIMEOUT, with the horizons it tried) is
waited for before the child is killed."""
_POLL_S = 0.05
"""How often the parent looks at the cancel event while a child works (seconds)."""
_LONGEST_WAIT_S = 3600.0
"""Longest single wait for an answer (``select`` refuses timeouts beyond about 9e9 s)."""
_HEADER = struct.Struct("<Q")
"""Every message is its pickle's length, then the pickle."""
_WATCH_S = 0.1
"""How often a child looks whether its parent is still there (seconds)."""
_SERVE = "from joinery.planners.child import serve; serve()"
_idle: list[_Child] = []
_idle_lock = threading.Lock()


def run(function: Callable[..., T], args: tuple[Any, ...], deadline: float | None,
        cancel: threading.Event | None) -> T | PlanStatus:
    """``function(*args, deadline)`` in a child process (``function`` a module-level function,
    everything picklable): what it returned, or TIMEOUT once ``deadline`` (``time.monotonic()``
    seconds) plus ``GRACE_S`` has passed, or CANCELLED once ``cancel`` is set. What it raised is
    raised here; a child that dies raises ``JoineryError``."""
    child = _take()
    try:
        child.send((function, args, deadline, logging.getLogger(function.__module__).getEffectiveLevel()))
        stop = child.wait(deadline, cancel)
    except BaseException:  # Ctrl-C in the middle: the child's answer would come to nobody
        child.kill()
        raise
    if stop is not None:
        child.kill()
        log.debug("solver process %d killed: %s", child.process.pid, stop.value)
        return stop
    answer, records = child.receive(function)
    with _idle_lock:
        _idle.append(child)
    for name, level, message in records:
        logging.getLogger(name).log(level, "%s", message)
    if isinstance(answer, BaseException):
        raise answer
    return cast(T, answer)


def pids() -> list[int]:
    """The process ids of the children alive and waiting for a search (for measuring them)."""
    with _idle_lock:
        return [child.process.pid for child in _idle if child.process.poll() is None]


def _take() -> _Child:
    """An idle child, else a new one."""
    with _idle_lock:
        while _idle:
            child = _idle.pop()
            if child.process.poll() is None:
                return child
            child.kill()
    return _Child()


class _Child:
    """One child process and its pipes, seen from the parent."""

    def __init__(self) -> None:
        self.errors = tempfile.TemporaryFile()
        command = [sys.executable, "-P", "-c", _SERVE, str(os.getpid())]
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.errors)
        assert self.process.stdin is not None and self.process.stdout is not None
        self.requests: IO[bytes] = self.process.stdin
        self.answers: IO[bytes] = self.process.stdout

    def send(self, message: object) -> None:
        _write(self.requests, message)

    def wait(self, deadline: float | None, cancel: threading.Event | None) -> PlanStatus | None:
        """None once the answer is there (or the child died), else why the child must be stopped."""
        kill_at = math.inf if deadline is None else deadline + GRACE_S
        while True:
            if cancel is not None and cancel.is_set():
                return PlanStatus.CANCELLED
            left = kill_at - time.monotonic()
            if left <= 0:
                return PlanStatus.TIMEOUT
            piece = min(left, _POLL_S if cancel is not None else _LONGEST_WAIT_S)
            if select.select([self.answers], [], [], piece)[0]:
                return None

    def receive(self, function: Callable[..., object]) -> tuple[Any, list[tuple[str, int, str]]]:
        """The answer and the child's log records; ``JoineryError`` when the child died instead."""
        message = _read(self.answers)
        if message is None:
            code = self.process.wait()
            self.errors.seek(0)
            tail = "\n".join(self.errors.read().decode(errors="replace").strip().splitlines()[-15:])
            self.kill()
            how = f"was killed by signal {-code}" if code < 0 else f"exited with status {code}"
            raise JoineryError(f"the solver process running {function.__name__} {how}"
                               + (f":\n{tail}" if tail else " (no message)"))
        answer, records = message
        return answer, records

    def kill(self) -> None:
        self.process.kill()
        self.process.wait()
        for stream in (self.requests, self.answers, self.errors):
            stream.close()


def _close_idle() -> None:
    """At exit: end every idle child (each exits at the end of its input)."""
    with _idle_lock:
        for child in _idle:
            child.requests.close()
        for child in _idle:
            try:
                child.process.wait(1.0)
            except subprocess.TimeoutExpired:
                child.process.kill()
        _idle.clear()


atexit.register(_close_idle)


def _write(stream: IO[bytes], message: object) -> None:
    data = pickle.dumps(message)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def _read(stream: IO[bytes]) -> Any:
    """The next message, or None at the end of the stream."""
    header = stream.read(_HEADER.size)
    if len(header) < _HEADER.size:
        return None
    (size,) = _HEADER.unpack(header)
    data = stream.read(size)
    return pickle.loads(data) if len(data) == size else None


# -- the child's side --------------------------------------------------------------------
class _Records(logging.Handler):
    """Keeps the child's log records to send back with the answer."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[tuple[str, int, str]] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append((record.name, record.levelno, record.getMessage()))


def serve() -> None:
    """The child: answer requests from stdin until it ends (``sys.argv[1]`` is the parent's pid)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    threading.Thread(target=_watch, args=(int(sys.argv[1]),), name="joinery-solver-watch", daemon=True).start()
    requests, answers = os.fdopen(0, "rb"), os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # nothing the search prints can garble the answers
    kept = _Records()
    logging.getLogger().addHandler(kept)
    while (request := _read(requests)) is not None:
        function, args, deadline, level = request
        logging.getLogger().setLevel(level)
        try:
            answer = function(*args, deadline)
        except Exception as exc:  # noqa: BLE001 - raised again in the parent
            answer = _sendable(exc)
        _write(answers, (answer, kept.records))
        kept.records = []


def _watch(parent: int) -> None:
    """End this process once ``parent`` is no longer its parent (it died: the child was adopted)."""
    while os.getppid() == parent:
        time.sleep(_WATCH_S)
    os._exit(1)


def _sendable(exc: Exception) -> Exception:
    """``exc`` if it survives pickling, else a ``JoineryError`` saying what it was; an error that
    is not the project's own carries the child's traceback as a note."""
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:  # noqa: BLE001 - any unpicklable exception
        exc = JoineryError(f"{type(exc).__name__}: {exc}")
    if not isinstance(exc, JoineryError):
        exc.add_note("in the solver process:\n" + "".join(traceback.format_exception(exc)))
    return exc
