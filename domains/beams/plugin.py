"""The beam assembly as a task domain, registered through ``joinery.domains`` like any plugin.

A beams task file names the assembly and the beam set (paths relative to the file),
and how the cell observes the beams and pegs (``ground_truth``, the default: the
simulation's poses; ``camera``: the cell's cameras and registration,
``domains/beams/sensing.py``, which builds D1 but not yet D4)::

    assembly: ../d1.xml
    beams: ../ramp_beams.xml
    observation: camera
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast
from weakref import WeakKeyDictionary

import numpy as np

from joinery.domains.api import Domain, Progress, TaskSettings, World
from joinery.domains.robot.fluents import held_part
from joinery.errors import ConfigError
from joinery.hookspecs import hookimpl
from joinery.planners.pipeline import Start
from joinery.planners.result import Action, State
from joinery.se3 import Pose
from joinery.settings import kind
from joinery.skills.api import SkillCall
from joinery.skills.context import SkillContext, SkillSettings
from joinery.skills.sim.settings import SimSettings
from joinery.skills.sim.world import SimWorld

from . import faults
from .facts import ROBOT
from .fluents import fastened_pegs_f, misaligned, misaligned_beams, things_in_assembly
from .observe import Observer, mismatches
from .pddl import write_pddl
from .task import BeamTask

if TYPE_CHECKING:
    from .sensing import CameraPoses

OBSERVATIONS = ("camera", "ground_truth")
"""How a beams task observes its things (key ``observation``)."""
SKILLS = frozenset({"move_f", "move_local", "pick_up_f", "putdown_f", "assemble_f_square", "assemble_f_cap",
                    "assemble_f_through", "assemble_f_rotate", "fasten", "push"})
"""The fine actions of the beam domain (each needs a skill)."""


@dataclass(frozen=True)
class BeamSettings:
    """A beams task: the assembly XML and the beam-set XML (absolute paths)."""

    assembly: Path
    beams: Path
    observation: str = "ground_truth"

    @property
    def name(self) -> str:
        return self.assembly.stem

    def as_dict(self) -> dict[str, Any]:
        return {"assembly": str(self.assembly), "beams": str(self.beams), "observation": self.observation}


class BeamDomain:
    """RAMP beam assemblies built by the Panda in the simulated cell."""

    name = "beams"
    keys: tuple[str, ...] = ("assembly", "beams", "observation")
    tree: Path | None = None
    simulation = SimSettings()

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> BeamSettings:
        problems: list[str] = []
        paths: dict[str, Path] = {}
        observation = section.get("observation", "ground_truth")
        if observation not in OBSERVATIONS:
            problems.append(f"key observation: expected one of {', '.join(OBSERVATIONS)}, found {observation!r}")
        for key in ("assembly", "beams"):
            if key not in section:
                problems.append(f"key {key} is missing (the {'assembly' if key == 'assembly' else 'beam-set'} "
                                f"XML file)")
                continue
            value = section[key]
            if not isinstance(value, str) or not value.strip():
                problems.append(f"key {key}: expected a path (a non-empty string), found {kind(value)} ({value!r})")
                continue
            path = Path(value).expanduser()
            path = path if path.is_absolute() else (base / path).resolve()
            if not path.is_file():
                problems.append(f"key {key}: {'is not a file' if path.exists() else 'file not found'}: {path}")
            paths[key] = path
        if problems:
            raise ConfigError(source, problems)
        return BeamSettings(paths["assembly"], paths["beams"], observation)

    def load(self, settings: TaskSettings) -> BeamCellTask:
        assert isinstance(settings, BeamSettings)
        return BeamCellTask(BeamTask.load(settings.assembly, settings.beams), observation=settings.observation)


@dataclass(frozen=True)
class BeamCellTask:
    """One beam assembly in the simulated cell: the executive's view of a ``BeamTask``."""

    task: BeamTask
    skill_settings: SkillSettings = SkillSettings()
    observation: str = "ground_truth"
    """``camera`` or ``ground_truth``."""
    _cameras: WeakKeyDictionary[SimWorld, CameraPoses] = field(default_factory=WeakKeyDictionary, compare=False)
    """The camera observer of each world this task observes (one per run)."""

    @property
    def name(self) -> str:
        return self.task.name

    @property
    def planning(self) -> BeamTask:
        return self.task

    @property
    def skills(self) -> frozenset[str]:
        return SKILLS

    @cached_property
    def observer(self) -> Observer:
        return Observer(self.task, self.skill_settings)

    def build_world(self, settings: SimSettings, seed: int) -> SimWorld:
        return SimWorld(self.task, settings, seed)

    def skill_context(self, world: World, rng: np.random.Generator) -> SkillContext:
        return SkillContext(world=cast(SimWorld, world), task=self.task, rng=rng, settings=self.skill_settings)

    def observe(self, world: World) -> Start:
        """What the cameras show (``observation: camera``), or the world's poses."""
        world = cast(SimWorld, world)
        return self.observer.observe(self.poses(world), world.gripper_pose(), world.held())

    def poses(self, world: SimWorld) -> dict[str, Pose]:
        """Every beam's and peg's pose as observed."""
        if self.observation == "camera":
            if world not in self._cameras:
                from .sensing import CameraPoses  # open3d: loaded only by runs that observe by camera

                self._cameras[world] = CameraPoses(self.task, world.seed)
            return self._cameras[world].poses(world)
        return {t: world.pose(t) for t in (*self.task.assembly.movable, *self.task.assembly.pegs)}

    def mismatches(self, expected: State, observed: State) -> list[str]:
        return mismatches(expected, observed)

    def needless(self, action: Action, world: World) -> str | None:
        if action.name == "push" and misaligned(action.args[1]) not in self.observe(world).fine:
            return "the beam is aligned: no push needed"
        return None

    def progress(self, state: State) -> Progress:
        assembly = self.task.assembly
        fastened = len(fastened_pegs_f(state))
        placed = len((things_in_assembly(state) & set(assembly.components)) - misaligned_beams(state))
        connections, beams = len(assembly.connections), len(assembly.components)
        complete = fastened == connections and placed == beams
        completion = fastened / connections if connections else placed / max(1, beams)
        return Progress(completion, complete, {"connections_fastened": fastened, "connections_total": connections,
                                                "beams_placed": placed, "beams_total": beams})

    def describe(self, state: State) -> dict[str, Any]:
        return {"fastened": sorted(fastened_pegs_f(state)), "misaligned": sorted(misaligned_beams(state)),
                "held": held_part(state, ROBOT)}

    def write_pddl(self, directory: Path) -> list[Path]:
        return write_pddl(self.task, directory)

    def inject_fault(self, call: SkillCall, world: World, rng: np.random.Generator) -> str | None:
        return faults.perturb(call, cast(SimWorld, world), self.task, rng)

    def audit(self, world: World) -> dict[str, Any]:
        """The camera observer's estimates against the truth (nothing when it read the truth)."""
        cameras = self._cameras.get(cast(SimWorld, world))
        return {"pose_estimates": cameras.errors.summary()} if cameras is not None else {}


@hookimpl
def joinery_register_domains(register: Callable[[Domain], None]) -> None:
    """Register the beam domain."""
    register(BeamDomain())
