"""pybullet's V-HACD on one closed solid, cached by a hash of the solid.

V-HACD is a file-to-file utility of the ``pybullet`` module that needs no physics client.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from joinery.skills.sim.bullet import pybullet

from ._meshfiles import read_obj, write_obj

log = logging.getLogger(__name__)


def vhacd_pieces(vertices: np.ndarray, triangles: np.ndarray, folder: Path) -> list[np.ndarray]:
    """Convex pieces (point sets) of one solid by V-HACD (resolution 100 000), cached in ``folder``."""
    key = hashlib.sha256(vertices.astype("<f8").tobytes() + triangles.astype("<i8").tobytes()).hexdigest()[:20]
    source, target = folder / f"vhacd_{key}_in.obj", folder / f"vhacd_{key}.obj"
    if not target.is_file():
        write_obj(source, [(vertices, triangles)])
        started = time.perf_counter()
        partial = target.with_suffix(f".{os.getpid()}.tmp")
        with _quiet():
            pybullet.vhacd(str(source), str(partial), str(folder / f"vhacd_{key}.log"), resolution=100000,
                           concavity=0.001, maxNumVerticesPerCH=64)
        partial.replace(target)
        source.unlink(missing_ok=True)
        log.info("V-HACD of a solid of %d triangles: %.2f s", len(triangles), time.perf_counter() - started)
    return [points for points, _ in read_obj(target)]


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence C-level stdout (V-HACD prints its progress)."""
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)
