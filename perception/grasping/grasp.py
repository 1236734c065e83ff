"""The one grasp value: what synthesis finds, the planner returns, the lift test executes
and the records write.

Frames: world frame, metres; ``pose`` is the world pose of the hand's base link
(``spec.base_link``) at the grasp.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from joinery.se3 import Pose


@dataclass(frozen=True)
class Placement:
    """Where synthesis put the primary pad: a surface point, the outward normal there, a
    roll (rad) and how far towards the fingertip (along the approach axis, m) of the pad
    point the contact is."""

    point: np.ndarray
    normal: np.ndarray
    roll: float
    depth: float = 0.0


def _no_points() -> np.ndarray:
    return np.zeros((0, 3))


@dataclass(frozen=True)
class Grasp:
    """A grasp of a hand: the hand's name, the base link's world ``pose``, the eigengrasp
    index, the amplitude at contact and the amplitude the hand is opened to while it
    approaches (0: fully open).

    What synthesis knows besides (zero or empty for a grasp given by hand): the score
    (Eq. 4) and the criteria P1 ``contact``, P2 ``recovery``, P3 ``task``; the predicted
    contact points (k, 3; world; the primary pad's first) with their cloud indices (k,) and
    each finger's push direction (k, 3); the ``placement`` the hand was closed from.
    """

    hand: str
    pose: Pose
    eigengrasp: int
    amplitude: float
    opening: float = 0.0
    score: float = 0.0
    contact: float = 0.0
    recovery: float = 0.0
    task: float = 0.0
    contacts: np.ndarray = field(default_factory=_no_points)
    contact_indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    pushes: np.ndarray = field(default_factory=_no_points)
    placement: Placement | None = None

    def as_dict(self) -> dict:
        """The grasp for a record (rounded; pose as its 4x4 matrix)."""
        return {"hand": self.hand, "pose": self.pose.matrix().round(6).tolist(), "eigengrasp": self.eigengrasp,
                "amplitude": round(self.amplitude, 4), "opening": round(self.opening, 4),
                "contacts": np.asarray(self.contacts).round(5).tolist(), "score": round(self.score, 4),
                "P1": round(self.contact, 4), "P2": round(self.recovery, 4), "P3": round(self.task, 4)}
