"""Run reports: the GIF Pillow reads back, and the completion plots."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from joinery.executive.report import plot_completion, plot_repeats, write_gif


def frames(n: int, height: int = 24, width: int = 32) -> list[np.ndarray]:
    out = []
    for i in range(n):
        frame = np.zeros((height, width, 3), np.uint8)
        frame[:, : (i + 1) * width // n] = (200, 40 * i % 256, 30)  # every frame differs
        out.append(frame)
    return out


def test_gif_has_every_frame_and_the_frame_time(tmp_path):
    path = write_gif(frames(6), tmp_path / "out" / "run.gif", seconds_per_frame=0.2)
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == 6
        assert gif.size == (32, 24)
        assert gif.info["duration"] == 200
        assert gif.info["loop"] == 0
        gif.seek(5)
        assert gif.convert("RGB").getpixel((31, 0))[0] > 150


@pytest.mark.parametrize(("bad", "message"), [
    ([], "no frames"),
    ([np.zeros((4, 4, 3), np.float32)], "frame 0"),
    ([np.zeros((4, 4, 3), np.uint8), np.zeros((4, 5, 3), np.uint8)], "frame 1"),
    ([np.zeros((4, 4), np.uint8)], "frame 0"),
])
def test_bad_frames_are_refused(tmp_path, bad, message):
    with pytest.raises(ValueError, match=message):
        write_gif(bad, tmp_path / "run.gif", 0.1)


def test_completion_plot_is_a_png(tmp_path):
    path = plot_completion([(0.0, 0.0), (12.0, 0.25), (40.5, 0.5), (80.0, 1.0)], tmp_path / "c" / "completion.png",
                           "d1 (seed 0)")
    with Image.open(path) as png:
        assert png.format == "PNG"
        assert png.size[0] > 100 and png.size[1] > 100


def test_repeats_plot_is_a_png(tmp_path):
    runs = [[(0.0, 0.0), (10.0, 0.5), (30.0, 1.0)], [(0.0, 0.0), (20.0, 0.25)], [(2.0, 0.0), (15.0, 0.75)]]
    with Image.open(plot_repeats(runs, tmp_path / "repeats.png", "easy")) as png:
        assert png.format == "PNG"


@pytest.mark.parametrize(("samples", "message"), [
    ([], "no completion samples"),
    ([(0.0, 0.0), (1.0, 1.5)], "outside 0..1"),
    ([(2.0, 0.0), (1.0, 0.5)], "not in order"),
])
def test_bad_samples_are_refused(tmp_path, samples, message):
    with pytest.raises(ValueError, match=message):
        plot_completion(samples, tmp_path / "c.png", "bad")
