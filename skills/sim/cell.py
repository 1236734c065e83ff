"""What every simulated cell shares: its physics, the control clock, the overview picture
and the snapshots of the run's GIF, and closing (``Cell``); with a Panda, the Panda and its
grasp too (``PandaCell``).

A cell (the beam cell ``SimWorld``, Tool Tidy's, a test's block cell) builds ``physics``
(and ``panda`` and ``gripper``), keeps its ``sim`` settings and calls ``_start_clock`` once
built; what it holds and where is its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Self

import numpy as np

from joinery.se3 import Pose

from .gripper import Gripper
from .panda import Panda
from .physics import BodyState, Physics
from .settings import SimSettings


class Cell:
    """The executive's ``World`` on a ``Physics`` (attributes set by the cell while it builds)."""

    physics: Physics
    sim: SimSettings
    _steps: int
    """Physics steps since time 0 (``_start_clock``)."""
    _substeps: int
    _period: float

    def _start_clock(self) -> None:
        """Time 0 of the cell: the steps taken while building it (settling included) do not count."""
        self._steps, self._substeps, self._period = 0, self.sim.substeps, self.sim.control_period

    def step(self) -> None:
        """Advance one control period (the executive's ``World``)."""
        self.physics.step(self._substeps)
        self._steps += self._substeps

    @property
    def time(self) -> float:
        """Simulated seconds since time 0."""
        return self._steps * self.sim.time_step

    @property
    def steps(self) -> int:
        """Control periods stepped since time 0."""
        return self._steps // self._substeps

    @property
    def dt(self) -> float:
        """One control period (s)."""
        return self._period

    def capture(self, width: int = 320, height: int = 240) -> np.ndarray:
        """RGB image (height × width × 3, uint8) of the cell from the settings' fixed camera."""
        return self.physics.overview(self.sim, width, height)

    def snapshot(self) -> tuple[BodyState, ...]:
        """Where every body of the cell is now (``Physics.snapshot``)."""
        return self.physics.snapshot()

    def show(self, states: Sequence[BodyState]) -> None:
        """Pose this cell's bodies as ``states`` has them, for a picture (``Physics.show``)."""
        self.physics.show(states)

    def close(self) -> None:
        """Close the cell; idempotent."""
        self.physics.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class PandaCell(Cell):
    """A cell with a Panda: its side of the cell (attributes set by the cell while it builds)."""

    panda: Panda
    gripper: Gripper

    def step(self) -> None:
        """Advance one control period; released bodies clear of the hand collide with it again."""
        super().step()
        self.gripper.restore_collisions()

    def gripper_pose(self) -> Pose:
        """World pose of the Panda's grasp target (z out of the hand, fingers along y)."""
        return self.panda.ee_pose()

    def held(self) -> str | None:
        """What the Panda holds, None when its hand is empty."""
        return self.gripper.held

    def release(self) -> str | None:
        """Let go of what the hand holds (it rests where it is); returns its name."""
        return self.gripper.release()

    def close(self) -> None:
        """Close the cell (and the Panda's kinematic copy); idempotent."""
        panda = getattr(self, "panda", None)
        if panda is not None:
            panda.close()
        super().close()
