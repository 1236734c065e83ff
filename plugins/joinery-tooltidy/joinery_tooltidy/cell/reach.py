"""The poses a Tool Tidy task sends the Panda to, and whether it reaches them: checked when the task is loaded.

The areas' check (``settings``) knows their corners and the board's (``scene.board``) its
pockets' outlines, not the poses the arm goes to. ``unreachable`` tries each with the Panda's
IK (its kinematic copy, milliseconds a pose) and names the task-file key of every one out of
reach, before anything is built: the views over the workbench (key ``workbench``), over the
board and ``above_board`` (``board``), the handover point (``handover_zone``) and, per pocket
(``board``), the look into it and the held tool's way down into it (``above_Q``,
``approach_Q``, ``in_Q``: the gripper over the pocket's rest pose, turned about z as a grasp
may have it).

A look into a pocket has the wrist camera over the pocket's centre, its image's width along the
outline's long axis (``look_poses``): two orientations half a turn apart, whose grippers lie on
either side of the camera; ``reached`` takes the first the arm reaches (the one nearer the base
may not be).

World frame, metres; a pose is the gripper's grasp target (``skills.sim.panda.EE_LINK``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from joinery.errors import SimulationError
from joinery.perception.camera import D415
from joinery.perception.registration import principal_axis
from joinery.se3 import Pose
from joinery.skills.sim.panda import HAND_LINK, Panda
from joinery.skills.sim.physics import Physics

from ..planning.model import APPROACH, HOVER, VIEW_HEIGHT, view_positions
from ..scene import Pocket
from ..settings import TidySettings
from . import board as _board

DOWN = np.array([0.0, 0.0, -1.0])
LOOK_MARGIN = 0.02
"""Margin (m) around a pocket's outline that a look into it keeps in view."""
TURNS = (0.0, math.pi / 2, math.pi, -math.pi / 2)
"""Turns (rad) about z of a gripper pointing down tried for a pose whose turn a grasp decides."""
CAMERA_ON_HAND = Pose.translation_only(0.065, 0.0, 0.03)
"""The wrist camera in the Panda hand's link frame (link 8): beside the fingers, looking along the hand's z."""


def looking_down(position: np.ndarray, turn: float = 0.0) -> Pose:
    """The gripper at ``position`` pointing down, its x along the world's turned by ``turn`` (rad) about z."""
    return Pose.from_axes(np.array([math.cos(turn), math.sin(turn), 0.0]), DOWN, np.asarray(position, float))


def camera_in_gripper(panda: Panda) -> Pose:
    """The wrist camera in the gripper's frame (fixed on the hand: any posture gives it)."""
    return panda.ee_pose().inverse() @ panda.physics.link_pose(panda.name, HAND_LINK) @ CAMERA_ON_HAND


def look_poses(pocket: Pocket, camera: Pose, view_scale: float) -> tuple[Pose, Pose]:
    """The two gripper poses from which the wrist camera (``camera``: in the gripper's frame), looking
    straight down, has all of ``pocket`` in view: over the outline's centre, the image's width along
    its long axis either way, at least ``HOVER`` above the pocket floor and higher for a long pocket
    (``LOOK_MARGIN`` around the outline); ``view_scale`` as ``TidySkillSettings.view_scale``."""
    outline = pocket.outline
    centre = (outline.min(axis=0) + outline.max(axis=0)) / 2
    angle, _ = principal_axis(outline)
    along = np.array([math.cos(angle), math.sin(angle)])
    local = (outline - centre) @ np.column_stack([along, [-along[1], along[0]]])
    half = np.abs(local).max(axis=0) + LOOK_MARGIN
    k = D415.scaled(view_scale)
    height = max(HOVER, float(half[0] * k.fx / k.cx), float(half[1] * k.fy / k.cy))
    out = []
    for sign in (1.0, -1.0):
        x = sign * np.array([along[0], along[1], 0.0])
        out.append(Pose.from_axes(x, DOWN, np.array([*centre, _board.FLOOR + height])) @ camera.inverse())
    return out[0], out[1]


def reaches(panda: Panda, pose: Pose) -> bool:
    """Whether the arm's IK reaches ``pose`` (from any of its seed postures)."""
    try:
        panda.ik_checked(pose)
    except SimulationError:
        return False
    return True


def reached(panda: Panda, poses: Sequence[Pose]) -> Pose | None:
    """The first of ``poses`` the arm reaches (None: none)."""
    return next((pose for pose in poses if reaches(panda, pose)), None)


def _waypoints(settings: TidySettings, pockets: Sequence[Pocket], camera: Pose, view_scale: float
               ) -> list[tuple[str, str, list[Pose]]]:
    """(key, what, the poses of which the arm must reach one) for every waypoint of the task."""
    out = [("workbench", f"the view {p.position.round(3).tolist()} over the workbench", [looking_down(p.position)])
           for p in view_positions(settings.workbench)]
    out += [("board", f"the view {p.position.round(3).tolist()} over the board", [looking_down(p.position)])
            for p in view_positions(settings.board)]
    def turned(key: str, what: str, spot: np.ndarray) -> tuple[str, str, list[Pose]]:
        return key, f"{what} {spot.round(3).tolist()}", [looking_down(spot, t) for t in TURNS]

    (bx, by) = settings.board.centre
    out += [turned("board", "above_board", np.array([bx, by, VIEW_HEIGHT])),
            turned("handover_zone", "the handover point", np.array(settings.handover_zone))]
    for pocket in pockets:
        looks = look_poses(pocket, camera, view_scale)
        spots = " or ".join(str(p.position.round(3).tolist()) for p in looks)
        out.append(("board", f"the look into {pocket.name} (the gripper at {spots})", list(looks)))
        for name, height in (("above", HOVER), ("approach", APPROACH), ("in", _board.DEPTH)):
            out.append(turned("board", f"{name}_{pocket.name}",
                              np.array([pocket.rest.x, pocket.rest.y, _board.FLOOR + height])))
    return out


def unreachable(settings: TidySettings, pockets: Sequence[Pocket], view_scale: float) -> list[str]:
    """A problem, naming its task-file key, for every waypoint of the task the Panda does not reach."""
    physics = Physics()
    panda = Panda(physics, visuals="hulls")
    try:
        camera = camera_in_gripper(panda)
        return [f"key {key}: {what} is out of the Panda's reach"
                for key, what, poses in _waypoints(settings, pockets, camera, view_scale)
                if reached(panda, poses) is None]
    finally:
        panda.close()
        physics.close()

