"""The wrist camera's view of the cell as it is now: a noisy D415 depth and colour image.

``capture`` ray casts (``perception.render``, open3d) the table top (z = 0), the shadow
board's boxes (``board.tray``) and every tool's true mesh at its current pose
(``TidyWorld.pose``), then draws D415 depth noise (``perception.noise.add_noise``). The
robot and the person's hand are not rendered: the camera sees through its own arm and
fingers. The view's ``mask`` and ``part`` label the tools (``part``: the tool's index in
``world.tools``, -1 on the table and the board) for evaluating perception in tests;
perception itself reads only ``depth``, ``rgb`` and ``camera``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import replace
from functools import cache

import numpy as np

from joinery.perception.camera import D415, Camera
from joinery.perception.mesh import Mesh
from joinery.perception.noise import add_noise
from joinery.perception.objects import ObjectInstance, make_instance
from joinery.perception.primitives import box
from joinery.perception.render import Scene, View, render

from ..cell import board as _board
from ..cell.world import TidyWorld

log = logging.getLogger(__name__)

BOARD_COLOUR = (0.55, 0.4, 0.25)
"""Albedo of the shadow board (the simulation's colour of it)."""


@cache
def _instance(object_class: str, index: int) -> ObjectInstance:
    return make_instance(object_class, index)


def _board_meshes(world: TidyWorld) -> list[Mesh]:
    out = []
    for b in _board.tray(world.settings.board, world.scene.pockets):
        c, s = math.cos(b.yaw), math.sin(b.yaw)
        pose = np.eye(4)
        pose[:2, :2] = [[c, -s], [s, c]]
        pose[:3, 3] = b.centre
        out.append(box(2 * np.asarray(b.half)).transformed(pose))
    return out


def cell_scene(world: TidyWorld) -> tuple[Scene, np.ndarray]:
    """The cell now as one ray-casting scene, and the owner of every part of its mesh (the tool's
    index in ``world.tools``, -1 for the board)."""
    pieces: list[tuple[Mesh, np.ndarray, int]] = []
    for number, (name, tool) in enumerate(world.tools.items()):
        instance = _instance(tool.object_class, tool.instance)
        pieces.append((instance.mesh.transformed(world.pose(name).matrix()), instance.colours, number))
    pieces += [(m, np.array([BOARD_COLOUR]), -1) for m in _board_meshes(world)]
    joined = Mesh.joined([mesh for mesh, _, _ in pieces])
    colours = np.concatenate([albedo for _, albedo, _ in pieces])
    owner = np.concatenate([np.full(len(mesh.part_names), number, dtype=np.int64) for mesh, _, number in pieces])
    return Scene(joined, np.eye(4), colours), owner


def capture(world: TidyWorld, camera: Camera, rng: np.random.Generator, scale: float = 0.5) -> View:
    """A noisy D415 view (``D415.scaled(scale)``) through ``camera``'s pose of the cell as it is now."""
    start = time.perf_counter()
    scene, owner = cell_scene(world)
    view = render(scene, camera.with_intrinsics(D415.scaled(scale)))
    tool = np.where(view.mask, owner[np.maximum(view.part, 0)], -1)
    view = add_noise(replace(view, mask=tool >= 0, part=tool), rng)
    log.debug("captured %d x %d from %s in %.3f s", view.depth.shape[1], view.depth.shape[0],
              np.round(camera.centre, 3).tolist(), time.perf_counter() - start)
    return view
