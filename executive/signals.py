"""SIGTERM taken as Ctrl-C is, and child processes that die with their parent.

A scheduler, ``timeout``, systemd or a CI runner stops a command with SIGTERM: the command
then stops as it does at Ctrl-C (a run finishes its record, a sweep leaves its manifest
consistent) and exits 143 instead of 130.
"""

from __future__ import annotations

import ctypes
import logging
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

log = logging.getLogger(__name__)

EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143
"""128 + SIGINT, 128 + SIGTERM: the exit statuses of a command stopped by Ctrl-C or SIGTERM."""

_PR_SET_PDEATHSIG = 1


class Terminated(KeyboardInterrupt):
    """SIGTERM was received (a ``KeyboardInterrupt``: whatever handles Ctrl-C handles it too)."""


_terminations = 0


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    global _terminations
    _terminations += 1
    raise Terminated(f"signal {signal.Signals(signum).name}")


def terminations() -> int:
    """How many SIGTERMs ``stop_on_sigterm``'s handler took so far (a library that turns the
    ``Terminated`` it raised into a plain ``KeyboardInterrupt``, as Ray does while it waits, cannot
    hide one)."""
    return _terminations


def stop_on_sigterm() -> None:
    """From now on SIGTERM raises ``Terminated`` in the main thread (call it again after a library,
    such as Ray, installed a handler of its own). Does nothing outside the main thread."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)


@contextmanager
def deferred() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM back while a few steps that must not be cut apart run (a record
    moved into place); one that came meanwhile is raised when the steps are done."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    arrived: list[signal.Signals] = []
    handlers = {number: signal.signal(number, lambda signum, frame: arrived.append(signal.Signals(signum)))
                for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)
    if arrived:
        handler = handlers[arrived[0]]
        if callable(handler):
            handler(arrived[0], None)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(arrived[0])


def exit_status(interrupt: KeyboardInterrupt) -> int:
    """143 for SIGTERM, 130 for Ctrl-C."""
    return EXIT_TERMINATED if isinstance(interrupt, Terminated) else EXIT_INTERRUPTED


def die_with_parent() -> None:
    """Have the kernel kill this (child) process when its parent dies, however it dies (Linux's
    ``PR_SET_PDEATHSIG``; elsewhere nothing), and leave Ctrl-C and SIGTERM to the parent, which
    ends its children as it stops."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            log.warning("prctl(PR_SET_PDEATHSIG) failed: errno %d", ctypes.get_errno())
