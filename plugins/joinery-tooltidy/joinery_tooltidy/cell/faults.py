"""Faults of the Tool Tidy cell: after a skill succeeds, perturb the world physically (seeded).

- ``pick_up_for_f``: the tool drops out of the hand as the carry starts (it falls from the
  lift height back onto the workbench); the fingers sense it and the belief forgets the
  workbench, so the robot perceives it again and replans.

The executive draws whether a fault happens (``faults: {pick_up_for_f: 0.2}``); this module
decides what it does.
"""

from __future__ import annotations

import numpy as np

from joinery.skills.api import SkillCall

from .world import TidyWorld


def perturb(call: SkillCall, world: TidyWorld, rng: np.random.Generator) -> str | None:
    """Perturb the world as a fault of ``call``; what was done (None: nothing)."""
    if call.name == "pick_up_for_f":
        tool = world.release()
        return None if tool is None else f"{tool} dropped out of the hand as the carry started"
    return None
