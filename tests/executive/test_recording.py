"""The run's GIF: snapshots pose a copy of the world, a render process draws and writes the frames."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from PIL import Image

from joinery.domains.api import Posable
from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.plugin import BeamCellTask, BeamEpisode
from joinery.executive.recording import InlineRecorder, RenderProcess, recorder
from joinery.skills.sim import SimSettings
from tests.conftest import DATA

SMALL = SimSettings(frame_width=96, frame_height=72)


def _task() -> BeamCellTask:
    return BeamCellTask(BeamTask.load(DATA / "d1.xml", DATA / "ramp_beams.xml"), observation="ground_truth")


def _moved(world: SimWorld) -> None:
    """Move the arm and a beam away from where a fresh world has them."""
    world.panda.command(world.panda.home + np.array([0.4, 0.2, 0.0, 0.3, 0.0, 0.0, 0.0]))
    world.set_pose("b4", world.pose("b4").shifted(np.array([0.0, 0.05, 0.0])))
    for _ in range(120):
        world.step()


def test_a_copy_posed_from_a_snapshot_shows_what_the_world_shows():
    task = _task()
    with task.start(SMALL, 0).world as world, task.start(SMALL, 0).world as copy:
        _moved(world)
        assert isinstance(world, Posable)
        copy.show(world.snapshot())
        for name in ("b4", "b5", "peg_c1"):
            assert np.allclose(copy.pose(name).matrix(), world.pose(name).matrix(), atol=1e-9)
        assert np.allclose(copy.panda.q(), world.panda.q(), atol=1e-9)
        assert np.array_equal(copy.capture(96, 72), world.capture(96, 72))


def test_the_render_process_draws_every_snapshot_into_the_gif(tmp_path):
    task = _task()
    with task.start(SMALL, 0).world as world:
        process = RenderProcess(task, SMALL, 0)
        for _ in range(3):
            process.capture(world)
            _moved(world)
        result = process.finish(tmp_path / "run.gif")
    assert result.error is None and result.frames == 3 and result.path == tmp_path / "run.gif"
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames == 3 and gif.size == (96, 72)
        frames = []
        for index in range(3):
            gif.seek(index)
            frames.append(np.asarray(gif.convert("RGB"), dtype=float))
    assert np.abs(frames[0] - frames[2]).mean() > 1.0  # the arm moved between the first and last frame


@dataclass(frozen=True)
class _Unbuildable:
    """A task whose episode cannot start (in the render process it fails there)."""

    task: BeamCellTask

    def start(self, settings: SimSettings, seed: int) -> BeamEpisode:
        raise RuntimeError("no cell for this task")


def test_a_render_process_that_fails_says_why_and_writes_nothing(tmp_path):
    task = _task()
    with task.start(SMALL, 0).world as world:
        process = RenderProcess(_Unbuildable(task), SMALL, 0)  # type: ignore[arg-type]
        process.capture(world)
        result = process.finish(tmp_path / "run.gif")
    assert result.path is None and "no cell for this task" in (result.error or "")
    assert not (tmp_path / "run.gif").exists()


class _Flat:
    """A world that can draw itself but not be copied."""

    def capture(self, width: int, height: int) -> np.ndarray:
        return np.full((height, width, 3), 200, dtype=np.uint8)


def test_a_world_that_cannot_be_copied_is_drawn_in_the_run(tmp_path):
    task = _task()
    chosen = recorder(task, _Flat(), SMALL, 0)  # type: ignore[arg-type]
    assert isinstance(chosen, InlineRecorder)
    chosen.capture(_Flat())  # type: ignore[arg-type]
    result = chosen.finish(tmp_path / "run.gif")
    assert result.frames == 1 and result.path is not None and result.path.is_file()
    assert recorder(task, _Flat(), replace(SMALL, gif=False), 0) is None  # type: ignore[arg-type]
