"""The one rule for "stowed": the robot's look into a pocket (``looking.seen_stowed``, on what it
perceives) and the audit (``world.StowError.stowed``, on the simulation's truth) both judge by it.

A tool is stowed when the middle of its footprint lies within ``STOW_POSITION`` of where its
pocket pose puts it (horizontally, m), its yaw within ``STOW_ANGLE`` (rad) of the pocket's, and its
top stands no more than ``STOW_STANDING`` (m) higher than the tool's lying flat there (a tool
propped on a wall or lying on its side stands higher). Its tilt is not judged: a round handle
rolled about its axis, or a screwdriver upside down, rests in its pocket all the same.
"""

from __future__ import annotations

import math

STOW_POSITION = 0.010
"""A stowed tool's horizontal distance from its pocket pose at most (m)."""
STOW_ANGLE = math.radians(10.0)
"""A stowed tool's yaw error at most (rad)."""
STOW_STANDING = 0.010
"""How much higher (m) a stowed tool's top stands than lying flat in its pocket, at most (tools resting
in their pockets stand 1 to 6 mm higher, a long hammer tilted 1.4° on the floor's contacts 6 mm; a
brush on its side 5 to 7 mm, one propped on a wall more)."""


def stowed(horizontal: float, yaw: float, standing: float) -> bool:
    """Whether a tool ``horizontal`` m and ``yaw`` rad off its pocket pose, its top ``standing`` m higher
    than lying flat there, is stowed."""
    return horizontal <= STOW_POSITION and yaw <= STOW_ANGLE and standing <= STOW_STANDING


def why_not(horizontal: float, yaw: float, standing: float) -> str:
    """What keeps such a tool from counting as stowed, in words (empty: it is stowed)."""
    out = []
    if horizontal > STOW_POSITION:
        out.append(f"{horizontal * 1000:.1f} mm from its pocket pose (at most {STOW_POSITION * 1000:g})")
    if yaw > STOW_ANGLE:
        out.append(f"turned {math.degrees(yaw):.1f} deg from it (at most {math.degrees(STOW_ANGLE):g})")
    if standing > STOW_STANDING:
        out.append(f"standing {standing * 1000:.1f} mm higher than lying flat (at most {STOW_STANDING * 1000:g})")
    return ", ".join(out)
