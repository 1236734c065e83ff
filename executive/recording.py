"""The run's GIF: frames of the world on schedule, rendered beside the run in a process of its own.

pybullet's tiny renderer takes 50 to 100 ms for one 480×360 frame of the beam cell,
about what headless D1 spends simulating a whole second (64 ms), and the GIF takes two
frames a simulated second. So when the world is ``Posable``, a :class:`RenderProcess`
builds a copy of it from the same task and seed in a forked process (forked before the
run starts any thread: the task is not loaded again, nor the run's ``__main__``
imported again), and the run only sends it a snapshot (where every body is) per frame.
The copy is posed from the snapshot, rendered, and the frame quantised to a palette
there; at the end the process writes the GIF and reports its frames and seconds. A
world that is not posable is rendered in the run itself (:class:`InlineRecorder`).

A render process that fails never stops the run: its error is returned by ``finish``
(and logged), and the run goes on without a GIF. It leaves Ctrl-C and SIGTERM to the run
(which then calls ``finish``), writes nothing to the run's standard output or error (a
reader of ``joinery run ... | tee log`` waits for those to close), and is killed by the
kernel when the run dies, however it dies.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Protocol

import numpy as np
from PIL import Image

from joinery.domains.api import Posable, Task, World
from joinery.skills.sim.settings import SimSettings

from .report import write_gif
from .signals import die_with_parent

log = logging.getLogger(__name__)

FINISH_TIMEOUT = 600.0
"""Longest wait (s) for the render process to render the frames still queued and write the GIF."""


@dataclass(frozen=True)
class GifResult:
    """What became of a run's GIF: the file (None when none was written), its frames, the
    seconds spent rendering and writing them, and why there is none."""

    path: Path | None
    frames: int
    render_seconds: float
    error: str | None = None
    unwritten: str | None = None
    """Why the GIF file could not be written (a full disk, say); None when that is not what failed."""


class Recorder(Protocol):
    """Takes the run's frames and writes its GIF."""

    def capture(self, world: World) -> None:
        """Take a frame of the world as it is now."""

    def finish(self, path: Path) -> GifResult:
        """Write the GIF of every frame taken (nothing when no frame was) and stop."""
        ...


class InlineRecorder:
    """Renders every frame in the run's own process."""

    def __init__(self, size: tuple[int, int], seconds_per_frame: float):
        self.size, self.seconds_per_frame = size, seconds_per_frame
        self.frames: list[np.ndarray] = []
        self.seconds = 0.0

    def capture(self, world: World) -> None:
        started = time.perf_counter()
        self.frames.append(world.capture(*self.size))
        self.seconds += time.perf_counter() - started

    def finish(self, path: Path) -> GifResult:
        if not self.frames:
            return GifResult(None, 0, self.seconds)
        return _written(self.frames, path, self.seconds_per_frame, time.perf_counter() - self.seconds)


def _written(frames: Sequence[np.ndarray | Image.Image], path: Path, seconds_per_frame: float,
             started: float) -> GifResult:
    """Write the GIF (``started``: when its rendering started, ``perf_counter``); a file that cannot
    be written leaves no part of itself and says why."""
    try:
        write_gif(frames, path, seconds_per_frame)
    except OSError as error:
        path.unlink(missing_ok=True)
        why = error.strerror or str(error)
        return GifResult(None, len(frames), time.perf_counter() - started, f"cannot write {path}: {why}", why)
    return GifResult(path, len(frames), time.perf_counter() - started)


def _render(task: Task, sim: SimSettings, seed: int, frames: Connection, results: Connection,
            parent: int) -> None:
    """The render process: a copy of the world, posed and rendered per snapshot received."""
    die_with_parent()
    if os.getppid() != parent:  # the run died before the kernel was told to end this process with it
        os._exit(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (1, 2):
        os.dup2(devnull, stream)
    started = time.perf_counter()
    images: list[Image.Image] = []
    size = (sim.frame_width, sim.frame_height)
    try:
        copy = task.start(replace(sim, gui=False, robot_visuals="hulls"), seed)
        world = copy.world
        assert isinstance(world, Posable)
        try:
            while (message := frames.recv()) is not None:
                world.show(message)
                images.append(Image.fromarray(world.capture(*size)).quantize(colors=255))
        finally:
            copy.close()
        path = frames.recv()
        results.send(_written(images, path, sim.frame_every, started) if images else
                     GifResult(None, 0, time.perf_counter() - started))
    except Exception:  # the run must hear why, whatever went wrong here
        results.send(GifResult(None, len(images), time.perf_counter() - started, traceback.format_exc()))


class RenderProcess:
    """Sends snapshots to a render process that holds a copy of the world (see the module docstring)."""

    def __init__(self, task: Task, sim: SimSettings, seed: int):
        context = multiprocessing.get_context("fork")
        receive_frames, self._frames = context.Pipe(duplex=False)
        self._results, send_results = context.Pipe(duplex=False)
        self._process = context.Process(target=_render, name="joinery-render", daemon=True,
                                        args=(task, sim, seed, receive_frames, send_results, os.getpid()))
        self._process.start()
        receive_frames.close()
        send_results.close()
        self._error: str | None = None

    def capture(self, world: World) -> None:
        if self._error is not None:
            return
        assert isinstance(world, Posable)
        try:
            self._frames.send(world.snapshot())
        except OSError as error:  # the process died: go on without the GIF
            self._error = f"the render process stopped ({error})"
            log.error("%s", self._error)

    def finish(self, path: Path) -> GifResult:
        try:
            if self._error is None:
                self._frames.send(None)
                self._frames.send(path)
                if self._results.poll(FINISH_TIMEOUT):
                    result: GifResult = self._results.recv()
                    if result.error:
                        log.error("the render process failed:\n%s", result.error)
                    return result
                self._error = f"the render process did not finish within {FINISH_TIMEOUT:g} s"
        except (OSError, EOFError) as error:
            self._error = f"the render process stopped ({error})"
        finally:
            self._close()
        log.error("%s", self._error)
        return GifResult(None, 0, 0.0, self._error)

    def _close(self) -> None:
        self._frames.close()
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()  # it ignores SIGTERM, which is the run's
            self._process.join()
        self._results.close()


def recorder(task: Task, world: World, sim: SimSettings, seed: int) -> Recorder | None:
    """The run's recorder: None without a GIF; a render process for a posable world."""
    if not sim.gif:
        return None
    if isinstance(world, Posable):
        return RenderProcess(task, sim, seed)
    return InlineRecorder((sim.frame_width, sim.frame_height), sim.frame_every)
