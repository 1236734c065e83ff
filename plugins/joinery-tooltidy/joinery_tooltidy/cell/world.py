"""``TidyWorld``: the simulated Tool Tidy cell for one scene and one seed, on the ``Physics`` facade it owns.

World frame: the Panda's base at the origin, z up, metres, seconds; the table top is
z = 0 (as in ``scene``). A tool's pose is that of its object frame (``scene``'s
convention), not of its centre of mass. Bodies by name: ``table``, ``panda``, ``board``,
``person`` and the tools (``scene.Tool.name``).

- **Tools**: each held-out instance's true mesh as one dynamic body of convex pieces
  (``perception.grasping.bodies.create_object``: the cached decomposition, mass per
  class), with rolling friction ``ROLLING_FRICTION`` (a real handle does not roll on a
  bench; without it a screwdriver rocks on its round handle for seconds). Each is dropped
  from ``DROP`` above its seeded workbench pose and the world is stepped until every tool
  is at rest (``settle``); those steps come before time 0.
- **Shadow board**: a static tray of boxes (``board``), pockets ``board.DEPTH`` deep; a
  tool in its pocket rests at ``board.FLOOR``.
- **Person**: the kinematic hand at the handover point (``person``).
- **Panda**: ``skills.sim.panda.Panda``, as in the beam cell; a grasp is a fixed
  constraint made when both fingers touch the tool, and while held the tool does not
  collide with the robot (``SimWorld.grasp``).

The same scene and seed rebuild the same world (a new ``Physics``, deterministic
overlapping pairs), so the same commands give the same poses.
"""

from __future__ import annotations

import logging
import math
import time as _time
from dataclasses import dataclass, replace

import numpy as np

from joinery.errors import SimulationError
from joinery.perception.camera import D415, Camera, Intrinsics
from joinery.perception.grasping.bodies import ObjectBody, create_object
from joinery.perception.objects import make_instance
from joinery.se3 import Pose, pose_error
from joinery.skills.sim.cell import PandaCell
from joinery.skills.sim.gripper import GRASP_TOLERANCE, Gripper
from joinery.skills.sim.panda import HAND_LINK, Panda
from joinery.skills.sim.physics import Physics
from joinery.skills.sim.settings import SimSettings

from ..scene import Placement, Pocket, Scene, Tool, layout
from ..settings import TidySettings
from . import board as _board
from .person import WAITING, Hold, PersonHand
from .reach import CAMERA_ON_HAND
from .stowing import stowed

log = logging.getLogger(__name__)

ROBOT, TABLE, BOARD, PERSON = "panda", "table", "board", "person"
TIDY_SIMULATION = SimSettings(control_rate=240.0)
"""The cell's simulation settings unless a task file says otherwise: control at 240 Hz, where
the Tool Tidy bench was measured (the executive's default is 120 Hz)."""
DROP = 0.002
"""Height (m) above its seeded pose from which a tool is dropped to settle."""
ROLLING_FRICTION = 0.001
REST_SPEED = 0.002
"""Largest linear speed (m/s) of a tool at rest..."""
REST_SPIN = 0.02
"""... and angular speed (rad/s)."""
REST_STEPS = 24
"""Physics steps every tool must stay at rest for the world to count as settled."""
SETTLE_WINDOW = 0.5
"""Simulated seconds over which the audit measures whether a tool has settled."""
SETTLE_LIMIT = 3.0
"""Simulated seconds of settling before the build gives up (``SimulationError``)."""
PUT_AWAY = (0.0, 0.9, 0.05)
"""Where (world, m) the person puts handed-over tools: its own bench beside the cell."""


def yaw_of(pose: Pose) -> float:
    """Yaw (rad) of a frame's x axis about the world z."""
    x = pose.axis(0)
    return math.atan2(float(x[1]), float(x[0]))


def tilt_of(pose: Pose) -> float:
    """Angle (rad) between a frame's z axis and the world's."""
    return math.acos(float(np.clip(pose.axis(2)[2], -1.0, 1.0)))


def planar(place: Placement, z: float = 0.0) -> Pose:
    """The pose of a ``Placement`` at height ``z`` (m)."""
    c, s = math.cos(place.yaw), math.sin(place.yaw)
    return Pose.from_rotation(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), (place.x, place.y, z))


@dataclass(frozen=True)
class StowError:
    """How far a tool is from resting in its pocket: the horizontal distance of its centre (the middle
    of its bounding box) from where the pocket pose puts it (``offset``, m), its yaw error (rad), linear
    (m/s) and angular (rad/s) speed, how much higher its top stands than resting in its pocket
    (``standing``, m); and, to explain it, how much higher its centre stands (``rise``, m), its tilt
    (rad) and the distance of its object frame's origin (``origin``, m: the lowest point of its upright
    pose, which a tool lying upside down carries its whole height up)."""

    offset: float
    yaw: float
    speed: float
    spin: float
    standing: float = 0.0
    rise: float = 0.0
    tilt: float = 0.0
    origin: float = 0.0

    @property
    def stowed(self) -> bool:
        """Stowed by the one rule (``stowing.stowed``), and settled."""
        return stowed(self.offset, self.yaw, self.standing) and self.speed <= REST_SPEED and self.spin <= REST_SPIN


class TidyWorld(PandaCell):
    """The simulated cell for ``settings`` and ``seed`` (the scene is ``scene.layout(settings, seed)``)."""

    def __init__(self, settings: TidySettings, sim: SimSettings = TIDY_SIMULATION, seed: int = 0,
                 scene: Scene | None = None):
        started = _time.perf_counter()
        self.settings, self.sim, self.seed = settings, sim, seed
        self.scene = layout(settings, seed) if scene is None else scene
        self.physics = Physics(gui=sim.gui, time_step=sim.time_step, solver_iterations=sim.solver_iterations)
        """The pybullet world; bodies in it are named as the module docstring says."""
        self.tools: dict[str, Tool] = {t.name: t for t in self.scene.tools}
        self.pockets: dict[str, Pocket] = {p.tool: p for p in self.scene.pockets}
        self._bodies: dict[str, ObjectBody] = {}
        self._vertices: dict[str, np.ndarray] = {}
        self.handed_over: dict[str, float] = {}
        """Tools the person took away, with the share of its grip that was on the handle."""
        try:
            self.physics.load_urdf(TABLE, "plane.urdf", fixed=True)
            self.panda = Panda(self.physics, finger_gap=sim.finger_gap, name=ROBOT, visuals=sim.robot_visuals)
            self.gripper = Gripper(self.physics, self.panda, ROBOT)
            self._build_board()
            self.person = PersonHand(self.physics, Pose.translation_only(*self.scene.handover), PERSON)
            for tool, place in zip(self.scene.tools, self.scene.poses, strict=True):
                instance = make_instance(tool.object_class, tool.instance)
                body = create_object(self.physics, tool.name, instance, planar(place, DROP))
                self.physics.bullet.changeDynamics(body.uid, -1, rollingFriction=ROLLING_FRICTION)
                self._bodies[tool.name] = body
                self._vertices[tool.name] = instance.mesh.vertices
            self.settle_steps = self.settle()
            self._start_clock()
        except BaseException:
            self.close()
            raise
        self.build_seconds = _time.perf_counter() - started
        log.info("tooltidy cell (seed %d): %d tools, board of %d boxes, settled in %d steps, built in %.2f s",
                 seed, len(self.tools), self.board_boxes, self.settle_steps, self.build_seconds)

    # -- building -------------------------------------------------------------
    def _build_board(self) -> None:
        """The tray as one static multibody: pybullet takes at most ``_board.COMPOUND`` shapes per
        compound, so the boxes go in chunks, the first as the base, the rest as links on fixed joints."""
        bullet = self.physics.bullet
        boxes = _board.tray(self.settings.board, self.scene.pockets)
        self.board_boxes = len(boxes)
        shapes, looks = [], []
        for i in range(0, len(boxes), _board.COMPOUND):
            chunk = boxes[i:i + _board.COMPOUND]
            kinds = [bullet.GEOM_BOX] * len(chunk)
            half, centres = [list(b.half) for b in chunk], [list(b.centre) for b in chunk]
            turns = [bullet.getQuaternionFromEuler([0.0, 0.0, b.yaw]) for b in chunk]
            shapes.append(bullet.createCollisionShapeArray(kinds, halfExtents=half, collisionFramePositions=centres,
                                                           collisionFrameOrientations=turns))
            looks.append(bullet.createVisualShapeArray(kinds, halfExtents=half, visualFramePositions=centres,
                                                       visualFrameOrientations=turns,
                                                       rgbaColors=[[0.55, 0.4, 0.25, 1.0]] * len(chunk)))
        if min(shapes) < 0 or min(looks) < 0:
            raise SimulationError("pybullet could not create the shadow board's shapes")
        links = len(shapes) - 1
        uid = self.physics.create_body(
            BOARD, 0.0, shapes[0], looks[0], linkMasses=[0.0] * links,
            linkCollisionShapeIndices=shapes[1:], linkVisualShapeIndices=looks[1:],
            linkPositions=[[0, 0, 0]] * links, linkOrientations=[[0, 0, 0, 1]] * links,
            linkInertialFramePositions=[[0, 0, 0]] * links, linkInertialFrameOrientations=[[0, 0, 0, 1]] * links,
            linkParentIndices=[0] * links, linkJointTypes=[bullet.JOINT_FIXED] * links,
            linkJointAxis=[[0, 0, 1]] * links)
        for link in range(-1, links):
            bullet.changeDynamics(uid, link, lateralFriction=0.8)

    def settle(self, limit: float = SETTLE_LIMIT) -> int:
        """Step until every tool has been at rest for ``REST_STEPS`` steps; returns the steps taken.

        Raises ``SimulationError`` naming the tools still moving after ``limit`` simulated seconds.
        """
        quiet, steps = 0, 0
        while quiet < REST_STEPS:
            if steps * self.physics.time_step > limit:
                moving = [n for n in self.tools if not self._at_rest(n)]
                raise SimulationError(f"tooltidy cell (seed {self.seed}): {', '.join(moving)} still moving after "
                                      f"{limit} s of settling")
            self.physics.step()
            steps += 1
            quiet = quiet + 1 if all(self._at_rest(n) for n in self.tools) else 0
        return steps

    def _at_rest(self, name: str) -> bool:
        v, w = self.physics.velocity(name)
        return bool(np.linalg.norm(v) <= REST_SPEED and np.linalg.norm(w) <= REST_SPIN)

    # -- time (the executive's World) -----------------------------------------
    def step(self) -> None:
        """Advance one control period (the person's hand grasps what both pads touch, also a tool
        the Panda still holds: that is how a handover passes it on)."""
        super().step()
        self.person.update({n: (self._vertices[n], b.frame_in_com) for n, b in self._bodies.items()})

    # -- tools ----------------------------------------------------------------
    def _body(self, name: str) -> ObjectBody:
        try:
            return self._bodies[name]
        except KeyError:
            raise SimulationError(f"no tool named {name} in the cell (tools: {', '.join(self._bodies)})") from None

    def pose(self, name: str) -> Pose:
        """World pose of the tool's object frame."""
        return self.physics.pose(name) @ self._body(name).frame_in_com

    def poses(self) -> dict[str, Pose]:
        return {n: self.pose(n) for n in self._bodies}

    def set_pose(self, name: str, pose: Pose) -> None:
        """Teleport a tool's object frame to ``pose``, at rest (scenario set-up; not a held tool)."""
        body = self._body(name)
        person = self.person.holding()
        if name == self.held() or (person is not None and person.tool == name):
            raise SimulationError(f"{name} is held: release it before moving it")
        self.physics.set_pose(name, pose @ body.frame_in_com.inverse())

    def workbench_pose(self, name: str) -> Pose:
        """Where the layout put the tool on the workbench (object frame, on the table)."""
        self._body(name)
        return planar(self.scene.poses[list(self.tools).index(name)])

    def pocket_pose(self, name: str) -> Pose:
        """Where the tool rests in its pocket (object frame on the pocket floor)."""
        self._body(name)
        return planar(self.pockets[name].rest, _board.FLOOR)

    def stow_error(self, name: str) -> StowError:
        """How far the tool is from resting in its pocket (see ``StowError``)."""
        now, target = self.pose(name), self.pocket_pose(name)
        yaw = abs((yaw_of(now) - yaw_of(target) + math.pi) % (2 * math.pi) - math.pi)
        v, w = self.physics.velocity(name)
        vertices = self._vertices[name]
        middle = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
        centre, wanted = now.transform(middle), target.transform(middle)
        standing = float(now.transform(vertices)[:, 2].max() - target.transform(vertices)[:, 2].max())
        return StowError(float(np.linalg.norm((centre - wanted)[:2])), yaw, float(np.linalg.norm(v)),
                         float(np.linalg.norm(w)), standing, float(centre[2] - wanted[2]), tilt_of(now),
                         float(np.linalg.norm(now.position - target.position)))

    def stowed(self, name: str) -> bool:
        """Whether the tool rests in its pocket (``StowError.stowed``)."""
        return self.stow_error(name).stowed

    def settled_stow_errors(self, seconds: float = SETTLE_WINDOW) -> dict[str, StowError]:
        """Every tool's ``StowError`` after stepping ``seconds``, its speed and spin the mean over
        that window (how far its frame moved, how far it turned, per second): a round handle's
        contact chatter (instantaneous spin of 0.1 rad/s while it stays put) is no motion."""
        before = {name: self.pose(name) for name in self.tools}
        steps = max(1, round(seconds / self.dt))
        for _ in range(steps):
            self.step()
        window = steps * self.dt
        out = {}
        for name, then in before.items():
            error = self.stow_error(name)
            moved, turned = pose_error(self.pose(name), then)
            out[name] = replace(error, speed=moved / window, spin=turned / window)
        return out

    # -- the person -----------------------------------------------------------
    def person_holds(self) -> Hold | None:
        """What the person's hand holds (the tool and the part of its mesh between the pads)."""
        return self.person.holding()

    def person_puts_away(self, name: str, handle_fraction: float) -> None:
        """The person takes the tool it holds away (onto its own bench, ``PUT_AWAY``, out of the
        cell's way) and opens its hand for the next; ``handed_over`` keeps the grip's handle share."""
        self.person.open()
        offset = np.array([0.0, 0.1 * len(self.handed_over), 0.0])
        self.set_pose(name, Pose.translation_only(*PUT_AWAY).shifted(offset))
        self.person.move_to(Pose.translation_only(*self.scene.handover) @ WAITING)
        self.handed_over[name] = handle_fraction

    # -- the Panda ------------------------------------------------------------
    def wrist_camera_pose(self) -> Pose:
        """World pose of the wrist camera (OpenCV axes: z forward along the hand's z, y along the fingers)."""
        return self.physics.link_pose(ROBOT, HAND_LINK) @ CAMERA_ON_HAND

    def wrist_camera(self, intrinsics: Intrinsics = D415) -> Camera:
        """The wrist camera now, as ``perception.camera.Camera``."""
        return Camera(intrinsics, self.wrist_camera_pose().matrix())

    def finger_distance(self, name: str) -> float:
        """Larger of the two fingers' distances to a tool (0 when both touch it), metres."""
        self._body(name)
        return self.gripper.finger_distance(name)

    def grasp_touched(self, tolerance: float = GRASP_TOLERANCE) -> str | None:
        """Attach whichever tool both fingers touch (within ``tolerance``), as a real gripper holds
        what is between its fingers; the tool's name, or None when they touch none."""
        for name in sorted(self._bodies, key=self.finger_distance):
            if self.finger_distance(name) > tolerance:
                return None
            if self.gripper.grasp(name, tolerance):
                return name
        return None

    def grasp(self, name: str, tolerance: float = GRASP_TOLERANCE) -> bool:
        """Attach the tool to the Panda hand if both fingers touch it (within ``tolerance``)."""
        self._body(name)
        return self.gripper.grasp(name, tolerance)
