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
(and logged), and the run goes on without a GIF.
"""

from __future__ import annotations

import logging
import multiprocessing
import signal
import time
import traceback
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Protocol

import numpy as np
from PIL import Image

from joinery.domains.api import DomainTask, Posable, World
from joinery.skills.sim.settings import SimSettings

from .report import write_gif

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
        started = time.perf_counter()
        write_gif(self.frames, path, self.seconds_per_frame)
        return GifResult(path, len(self.frames), self.seconds + time.perf_counter() - started)


def _render(task: DomainTask, sim: SimSettings, seed: int, frames: Connection, results: Connection) -> None:
    """The render process: a copy of the world, posed and rendered per snapshot received."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the run's to handle; it then calls finish
    started = time.perf_counter()
    images: list[Image.Image] = []
    size = (sim.frame_width, sim.frame_height)
    try:
        world = task.build_world(replace(sim, gui=False, robot_visuals="hulls"), seed)
        assert isinstance(world, Posable)
        try:
            while (message := frames.recv()) is not None:
                world.show(message)
                images.append(Image.fromarray(world.capture(*size)).quantize(colors=255))
        finally:
            world.close()
        path = frames.recv()
        if images:
            write_gif(images, path, sim.frame_every)
        results.send(GifResult(path if images else None, len(images), time.perf_counter() - started))
    except Exception:  # the run must hear why, whatever went wrong here
        results.send(GifResult(None, len(images), time.perf_counter() - started, traceback.format_exc()))


class RenderProcess:
    """Sends snapshots to a render process that holds a copy of the world (see the module docstring)."""

    def __init__(self, task: DomainTask, sim: SimSettings, seed: int):
        context = multiprocessing.get_context("fork")
        receive_frames, self._frames = context.Pipe(duplex=False)
        self._results, send_results = context.Pipe(duplex=False)
        self._process = context.Process(target=_render, args=(task, sim, seed, receive_frames, send_results),
                                        name="joinery-render", daemon=True)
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
            self._process.terminate()
            self._process.join()
        self._results.close()


def recorder(task: DomainTask, world: World, sim: SimSettings, seed: int) -> Recorder | None:
    """The run's recorder: None without a GIF; a render process for a posable world."""
    if not sim.gif:
        return None
    if isinstance(world, Posable):
        return RenderProcess(task, sim, seed)
    return InlineRecorder((sim.frame_width, sim.frame_height), sim.frame_every)
