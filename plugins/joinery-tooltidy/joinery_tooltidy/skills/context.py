"""What Tool Tidy's skills run with: the cell, the belief, the task's model, randomness, settings.

``TidyContext`` is an ``ArmContext`` (``joinery.skills.arm``): the arm helpers
drive the Panda with it. Gripper poses of the fine locations (world frame, grasp
target, z pointing down, fingers along the world y unless a grasp says otherwise):

- ``home``, ``view_k``, ``above_board``, ``handover``, ``above_T``: the position
  ``model.Location`` gives, the gripper pointing down (at a view the wrist camera looks
  down at the workbench);
- ``at_T``: ``PREGRASP`` above where T was perceived (the pick-up approaches from there);
- with a tool in hand, the pocket locations ``above_Q``/``approach_Q``/``in_Q`` are
  where the tool's estimated frame must be (its pocket's rest pose raised by the
  location's height, ``in_Q`` at the release height), and the gripper follows through
  the grasp in hand (``HeldGrasp.gripper_in_tool``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from joinery.errors import SkillError
from joinery.se3 import Pose
from joinery.skills.arm import ArmSettings

from ..cell import board as _board
from ..cell.reach import look_poses, looking_down, reached
from ..cell.world import TidyWorld, planar
from ..perception.belief import Belief
from ..planning.model import TidyModel
from ..scene import Pocket

PREGRASP = 0.20
"""Height (m) of ``at_T`` above the table: where a pick-up starts its approach."""


@dataclass(frozen=True)
class TidySkillSettings:
    """Tool Tidy's own skill settings (the arm's are ``ArmSettings``)."""

    view_scale: float = 0.5
    """Resolution of the wrist camera's views as a fraction of the D415's 1280 x 720."""
    identify_threshold: float = 0.8
    """A tool identified with a lower probability is uncertain: a second look is planned."""
    approach: float = 0.10
    """A grasp is approached along the gripper's axis from this far (m)."""
    lift: float = 0.10
    """A picked tool is lifted this high (m) before the carry check."""
    release_height: float = 0.004
    """At ``in_Q`` the tool's underside is this far (m) above the pocket's walls: released there, it drops in."""
    grasp_tasks: tuple[tuple[str, str], ...] = (("stow", "stability"), ("handover", "handover"))
    """The grasp task each looked-ahead purpose plans with."""
    baseline: bool = False
    """Plan every grasp without a task model (the thesis's baseline), whatever the purpose."""
    settle_time: float = 0.5
    """Simulated seconds a released tool is left to settle before it is judged."""


@dataclass
class TidyContext:
    """The skills' context for one run."""

    world: TidyWorld
    belief: Belief
    pockets: tuple[Pocket, ...]
    rng: np.random.Generator
    settings: ArmSettings = field(default_factory=ArmSettings)
    tidy: TidySkillSettings = field(default_factory=TidySkillSettings)

    @property
    def dt(self) -> float:
        return self.world.dt

    def model(self) -> TidyModel:
        """The planner's model of the cell as now believed."""
        return TidyModel(self.world.settings, self.pockets, self.belief.observation())

    def grasp_task(self, purpose: str) -> str:
        """The grasp task a pick-up for ``purpose`` plans with (``baseline`` in baseline runs)."""
        if self.tidy.baseline:
            return "baseline"
        return dict(self.tidy.grasp_tasks)[purpose]

    def pocket(self, name: str) -> Pocket:
        for pocket in self.pockets:
            if pocket.name == name:
                return pocket
        raise SkillError(f"no pocket named {name} (pockets: {', '.join(p.name for p in self.pockets)})")

    # -- fine locations ---------------------------------------------------------------
    def location_pose(self, name: str, model: TidyModel | None = None) -> Pose:
        """The gripper's pose at fine location ``name`` as now believed (see the module docstring);
        ``model``: the believed model when the caller has it already."""
        model = model or self.model()
        location = model.locations.get(name)
        if location is None:
            raise SkillError(f"no fine location {name} in the cell as believed (known: {', '.join(model.locations)})")
        position = location.pose.position
        if name.startswith("at_"):
            position = position + np.array([0.0, 0.0, PREGRASP])
        held = self.belief.held
        if location.area == "board" and name != "above_board" and held is not None:
            pocket = next(p for p in self.pockets if name.endswith(p.name))
            return self.tool_target(pocket, float(position[2])) @ held.gripper_in_tool
        return looking_down(position)

    def pocket_look_pose(self, pocket: Pocket) -> Pose:
        """The gripper pose from which the wrist camera, looking straight down, has all of ``pocket``
        in view (``reach.look_poses``): the first of the two the arm reaches."""
        world = self.world
        camera = world.gripper_pose().inverse() @ world.wrist_camera_pose()
        poses = look_poses(pocket, camera, self.tidy.view_scale)
        return reached(world.panda, poses) or poses[0]

    def tool_target(self, pocket: Pocket, height: float) -> Pose:
        """Where a held tool's frame goes over ``pocket``: its rest pose raised by ``height`` (m; at
        height 0, ``in_Q``, the release pose: the underside ``release_height`` above the walls)."""
        rest = planar(pocket.rest, _board.FLOOR)
        lift = height if height > 0 else _board.DEPTH + self.tidy.release_height
        return rest.shifted(np.array([0.0, 0.0, lift]))


def yaw_difference(a: float, b: float) -> float:
    """|a - b| wrapped to [0, π] (rad)."""
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)
