"""Many independent calls on Ray: an embedded local cluster by default, an existing one by address.

``Cluster`` starts Ray (``ray.init(num_cpus=workers)``, the machine's cores unless told) or
joins the cluster at ``address`` and runs calls of one function as Ray tasks of one CPU each,
at most ``slots`` at once, handing results back as they finish. A worker that dies is
retried by Ray (``RETRIES``); a call that raises, or whose worker died every time, comes
back as a ``CallFailure`` with its error and traceback. Ctrl-C cancels what is running
(each call gets a ``KeyboardInterrupt`` and ``STOP_GRACE`` seconds to finish its record,
then its worker is killed) and the ``KeyboardInterrupt`` goes on to the caller. SIGTERM
does the same and raises ``signals.Terminated``: Ray's own handler, which made SIGTERM
``sys.exit`` out of the driver with the calls still running (and the driver abort in Ray's
shut-down), is replaced as soon as Ray is up, and the handler from before is put back at the end.
A local Ray gets at most one worker per core of this machine.

A Ray already up in this process (a test module's, an application's) is used as it is and
left running at the end: it must have at least ``workers`` CPUs, and an ``address`` other than
its own (``auto`` included) is refused, since a process is connected to one Ray at a time.

``run_calls`` is the benchmarks' form: every result in call order (a failure raises), in this
process one after another when no ``ClusterOptions`` are given.
"""

from __future__ import annotations

import argparse
import logging
import os
import re
import signal
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any

from joinery.errors import ClusterError, ConfigError

from .signals import Terminated, stop_on_sigterm, terminations

log = logging.getLogger(__name__)

RETRIES = 2
"""Times Ray runs a call again whose worker process died (a crash, the out-of-memory killer)."""
COLOURS = re.compile(r"\x1b\[[0-9;]*m")
CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a cluster's head to answer before Ray is asked to join it."""
STOP_GRACE = 15.0
"""Seconds the calls running at Ctrl-C get to stop by themselves before their workers are killed."""


@dataclass(frozen=True)
class ClusterOptions:
    """Where calls run: ``workers`` CPUs of a local Ray started here (None: the machine's
    cores), or the Ray cluster at ``address`` (``host:port`` of its head, or ``auto``), at
    most ``workers`` calls at once there (None: one per CPU of the cluster)."""

    workers: int | None = None
    address: str | None = None
    log_to_driver: bool = False
    """Show the workers' output and logging here (off: it stays in Ray's session logs)."""

    @staticmethod
    def of(arguments: argparse.Namespace) -> ClusterOptions:
        """The options of parsed ``add_arguments`` (the workers' output shown with ``-v``)."""
        return ClusterOptions(workers=arguments.workers, address=arguments.address,
                              log_to_driver=getattr(arguments, "verbose", 0) > 0)

    def problems(self) -> list[str]:
        """What is wrong with the options, as a command line's problems."""
        if self.workers is not None and self.workers < 1:
            return [f"--workers {self.workers}: must be at least 1"]
        cores = local_cores()
        if self.workers is not None and self.address is None and self.workers > cores:
            return [f"--workers {self.workers}: this machine has {cores} cores and a local Ray runs one call per "
                    f"core, so at most --workers {cores} (more runs on a cluster: --address)"]
        if self.address is not None and not self.address.strip():
            return ["--address: expected host:port of a Ray cluster's head (or auto)"]
        return []


def local_cores() -> int:
    """The cores this process may run on (its CPU affinity: a container's share, not the host's)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


@dataclass(frozen=True)
class CallFailure:
    """A call that raised (or whose worker died on every try): what and where."""

    error: str
    traceback: str


class Cluster:
    """A context manager: Ray started (or joined at an address) on entry and shut down on exit, or
    the Ray already up in this process used and left running."""

    def __init__(self, options: ClusterOptions = ClusterOptions()) -> None:
        problems = options.problems()
        if problems:
            raise ConfigError("command line", problems)
        self.options = options
        self.slots = 0
        """How many calls run at once."""
        self.start_seconds = 0.0
        """Wall seconds starting (or joining) Ray took."""
        self._sigterm: Any = None
        """The SIGTERM handler from before Ray, put back at the end."""
        self._owns_ray = False
        """Ray was started (or joined) here, not found running: it is shut down at the end."""
        self._terminations = terminations()

    def __enter__(self) -> Cluster:
        import ray  # Ray loads only when calls are to run on it

        if self.options.address is not None:
            _check_reachable(self.options.address)
        started = time.monotonic()
        self._sigterm = signal.getsignal(signal.SIGTERM)
        if ray.is_initialized():
            _check_joinable(self.options)
            where = "already running in this process"
        else:
            self._start_ray()
            where = "joined at " + self.options.address if self.options.address else "started here"
        self._terminations = terminations()
        stop_on_sigterm()
        self.start_seconds = time.monotonic() - started
        cpus = _cpus()
        self.slots = min(cpus, self.options.workers) if self.options.workers else cpus
        log.info("Ray %s: %d CPUs, %d calls at once (ready in %.1f s)", where, cpus, self.slots, self.start_seconds)
        return self

    def _start_ray(self) -> None:
        import ray

        settings: dict[str, Any] = {"include_dashboard": False, "log_to_driver": self.options.log_to_driver,
                                    "logging_level": logging.INFO if self.options.log_to_driver else logging.ERROR}
        if self.options.address is None:
            settings["num_cpus"] = self.options.workers or local_cores()
        try:
            ray.init(address=self.options.address, **settings)
        except ConnectionError as exc:
            raise ConfigError("command line", [f"--address {self.options.address}: no Ray cluster answers there "
                                               f"({exc})"]) from exc
        except SystemExit as exc:  # Ray's own SIGTERM handler, there while Ray starts
            ray.shutdown()
            self._restore()
            if exc.code == signal.SIGTERM:
                raise Terminated(f"signal {signal.SIGTERM.name}") from None
            raise
        self._owns_ray = True

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        import ray

        try:
            if self._owns_ray:
                ray.shutdown()
        finally:
            self._restore()

    @property
    def terminated(self) -> bool:
        """SIGTERM came while Ray was up."""
        return terminations() > self._terminations

    def _restore(self) -> None:
        if self._sigterm is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, self._sigterm)

    def map_unordered(self, function: Callable[..., Any], calls: Sequence[tuple[Any, ...]],
                      on_start: Callable[[int], None] = lambda index: None) -> Iterator[tuple[int, Any]]:
        """``(index, function(*calls[index]))`` as each call finishes (a ``CallFailure`` when it
        raised); ``on_start(index)`` as each is handed to a worker."""
        import ray

        remote = ray.remote(num_cpus=1, max_retries=RETRIES)(function)
        waiting = deque(range(len(calls)))
        running: dict[Any, int] = {}
        try:
            while waiting or running:
                while waiting and len(running) < self.slots:
                    index = waiting.popleft()
                    on_start(index)
                    running[remote.remote(*calls[index])] = index
                done, _ = ray.wait(list(running), num_returns=1)
                for ref in done:
                    yield running.pop(ref), _result(ref)
        except KeyboardInterrupt as stop:
            _stop(list(running))
            if self.terminated and not isinstance(stop, Terminated):
                raise Terminated(f"signal {signal.SIGTERM.name}") from stop
            raise


def _check_reachable(address: str) -> None:
    """Refuse a ``host:port`` address where nothing answers (``ray.init`` would wait for it for good)."""
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or "://" in address:
        return  # auto, or a form Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise ConfigError("command line", [f"--address {address}: nothing answers there within "
                                           f"{CONNECT_TIMEOUT:g} s ({exc.strerror or exc}); is the head started "
                                           "(ray start --head)?"]) from exc


def _check_joinable(options: ClusterOptions) -> None:
    """Refuse options the Ray already up in this process cannot serve: too few CPUs, another address."""
    import ray

    running = ray.get_runtime_context().gcs_address
    if options.address is not None and options.address != running:
        raise ConfigError("command line", [f"--address {options.address}: this process is connected to the Ray at "
                                           f"{running} already, and to one Ray at a time"])
    cpus = _cpus()
    if options.workers is not None and options.workers > cpus:
        raise ConfigError("command line", [f"--workers {options.workers}: the Ray already running in this process "
                                           f"has {cpus} CPUs"])


def _cpus() -> int:
    """The CPUs of the Ray this process is connected to."""
    import ray

    return int(ray.cluster_resources().get("CPU", 1))  # type: ignore[no-untyped-call]


def _result(ref: Any) -> Any:
    import ray
    from ray.exceptions import RayError, RayTaskError

    try:
        return ray.get(ref)
    except RayTaskError as exc:  # the call raised: its own error and the worker's traceback
        cause = exc.cause if isinstance(exc.cause, BaseException) else exc
        return CallFailure(f"{type(cause).__name__}: {cause}", _plain(str(exc)))
    except RayError as exc:  # the worker died on every try, the task was lost
        return CallFailure(f"{type(exc).__name__}: {_plain(str(exc))}", _plain(str(exc)))


def _plain(text: str) -> str:
    """Ray's text without its terminal colours."""
    return COLOURS.sub("", text)


def _stop(refs: list[Any]) -> None:
    """Interrupt the running calls, wait ``STOP_GRACE`` s for them, then kill their workers."""
    import ray

    for ref in refs:
        ray.cancel(ref)
    try:
        _, left = ray.wait(refs, num_returns=len(refs), timeout=STOP_GRACE)
    except KeyboardInterrupt:  # a second Ctrl-C: no grace
        left = refs
    for ref in left:
        ray.cancel(ref, force=True)


def add_arguments(parser: argparse.ArgumentParser, without: str) -> None:
    """Add ``--workers`` and ``--address`` to a command; ``without`` says what it does without them."""
    parser.add_argument("--workers", type=int, metavar="N",
                        help=f"run on Ray, N at once (without --workers and --address: {without})")
    parser.add_argument("--address", metavar="ADDR", help="run on the Ray cluster whose head is ADDR (host:port, or "
                                                          "auto) instead of a local Ray")


def options_from(arguments: argparse.Namespace) -> ClusterOptions | None:
    """The ``ClusterOptions`` of parsed ``add_arguments``; None (in this process) when neither is given."""
    if arguments.workers is None and arguments.address is None:
        return None
    return ClusterOptions.of(arguments)


def run_calls(function: Callable[..., Any], calls: Sequence[tuple[Any, ...]], options: ClusterOptions | None = None,
              on_result: Callable[[int, Any], None] = lambda index, result: None) -> list[Any]:
    """Every ``function(*call)`` in call order: on Ray as ``options`` say, or here one after another
    when they are None; ``on_result(index, result)`` as each comes back. A call that raised raises
    (``ClusterError`` with the worker's traceback on Ray)."""
    results: list[Any] = [None] * len(calls)
    if options is None:
        for index, call in enumerate(calls):
            results[index] = function(*call)
            on_result(index, results[index])
        return results
    with Cluster(options) as cluster:
        for index, result in cluster.map_unordered(function, calls):
            if isinstance(result, CallFailure):
                raise ClusterError(f"{getattr(function, '__name__', function)} call {index} failed: {result.error}\n"
                                   f"{result.traceback}")
            results[index] = result
            on_result(index, result)
    return results
