"""The beam assembly as a task domain, registered through ``joinery.domains`` like any plugin.

A beams task file names the assembly and the beam set (paths relative to the file),
and how the cell observes the beams and pegs (``camera``, the default: the cell's
cameras and registration, ``domains/beams/perception/sensing.py``; ``ground_truth``: the
simulation's poses, for tests and for runs that study something else)::

    assembly: ../d1.xml
    beams: ../ramp_beams.xml
    observation: ground_truth
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from joinery.domains.api import Domain, Progress, TaskSettings
from joinery.domains.beams.cell import faults
from joinery.domains.beams.cell.world import SimWorld
from joinery.domains.beams.model.assembly import ROBOT
from joinery.domains.beams.perception.camera_placements import CAMERAS, Placements
from joinery.domains.beams.perception.observe import Observer, mismatches
from joinery.domains.beams.planning.fluents import fastened_pegs_f, misaligned, misaligned_beams, things_in_assembly
from joinery.domains.beams.planning.pddl import write_pddl
from joinery.domains.beams.planning.task import BeamTask
from joinery.domains.beams.skills.context import SkillContext
from joinery.domains.beams.skills.settings import SkillSettings
from joinery.domains.episode import EpisodeBase
from joinery.domains.robot.fluents import held_part
from joinery.errors import ConfigError
from joinery.hookspecs import hookimpl
from joinery.planners.pipeline import Start
from joinery.planners.result import Action, State
from joinery.se3 import Pose
from joinery.settings import kind, shown
from joinery.skills.api import SkillCall
from joinery.skills.sim.settings import SimSettings

if TYPE_CHECKING:
    from joinery.domains.beams.perception.sensing import CameraPoses

OBSERVATIONS = ("camera", "ground_truth")
"""How a beams task observes its things (key ``observation``)."""
DEFAULT_OBSERVATION = "camera"
SKILLS = frozenset({"move_f", "move_local", "pick_up_f", "putdown_f", "assemble_f_square", "assemble_f_cap",
                    "assemble_f_through", "assemble_f_rotate", "fasten", "push"})
"""The fine actions of the beam domain (each needs a skill)."""


@dataclass(frozen=True)
class BeamSettings:
    """A beams task: the assembly XML and the beam-set XML (absolute paths)."""

    assembly: Path
    beams: Path
    observation: str = DEFAULT_OBSERVATION
    cameras: Placements = CAMERAS
    """Eye and target (m, world) of each cell camera (key ``cameras``)."""
    source: str = field(default="command line", compare=False)
    """Where the settings were read (the task file), for the problems found when a run starts."""

    @property
    def name(self) -> str:
        return self.assembly.stem

    def as_dict(self) -> dict[str, Any]:
        return {"assembly": str(self.assembly), "beams": str(self.beams), "observation": self.observation,
                "cameras": [{"eye": list(eye), "target": list(target)} for eye, target in self.cameras]}


class BeamDomain:
    """RAMP beam assemblies built by the Panda in the simulated cell."""

    name = "beams"
    keys: tuple[str, ...] = ("assembly", "beams", "observation", "cameras")
    tree: Path | None = None
    simulation = SimSettings()

    def read(self, section: Mapping[str, Any], base: Path, source: str) -> BeamSettings:
        problems: list[str] = []
        paths: dict[str, Path] = {}
        observation = section.get("observation", DEFAULT_OBSERVATION)
        if observation not in OBSERVATIONS:
            problems.append(f"key observation: expected one of {', '.join(OBSERVATIONS)}, found {shown(observation)}")
        for key in ("assembly", "beams"):
            if key not in section:
                problems.append(f"key {key} is missing (the {'assembly' if key == 'assembly' else 'beam-set'} "
                                f"XML file)")
                continue
            value = section[key]
            if not isinstance(value, str) or not value.strip():
                problems.append(f"key {key}: expected a path (a non-empty string), "
                                f"found {kind(value)} ({shown(value)})")
                continue
            path = Path(value).expanduser()
            path = path if path.is_absolute() else (base / path).resolve()
            if not path.is_file():
                problems.append(f"key {key}: {'is not a file' if path.exists() else 'file not found'}: {path}")
            paths[key] = path
        cameras = _cameras(section["cameras"], problems) if "cameras" in section else CAMERAS
        if problems:
            raise ConfigError(source, problems)
        return BeamSettings(paths["assembly"], paths["beams"], observation, cameras, source)

    def load(self, settings: TaskSettings) -> BeamCellTask:
        assert isinstance(settings, BeamSettings)
        task = BeamTask.load(settings.assembly, settings.beams)
        return BeamCellTask(task, observation=settings.observation, cameras=settings.cameras, source=settings.source)


def _cameras(value: Any, problems: list[str]) -> Placements:
    """The ``cameras`` key: a list of ``{eye: [x, y, z], target: [x, y, z]}`` (m, world); the
    defaults, and each problem added to ``problems``, when it is not."""
    shape = "{eye: [x, y, z], target: [x, y, z]}"
    if not isinstance(value, list) or not value:
        problems.append(f"key cameras: expected a list of {shape}, found {shown(value)}")
        return CAMERAS
    cameras = []
    for index, camera in enumerate(value, 1):
        where = f"key cameras, camera {index}"
        if not isinstance(camera, dict) or set(camera) != {"eye", "target"}:
            problems.append(f"{where}: expected {shape}, found {shown(camera)}")
            continue
        eye, target = (_point(camera[key], f"{where}: {key}", problems) for key in ("eye", "target"))
        if eye is None or target is None:
            continue
        if eye == target:
            problems.append(f"{where}: eye and target are the same point {list(eye)}")
            continue
        cameras.append((eye, target))
    return tuple(cameras) if cameras else CAMERAS


def _point(value: Any, where: str, problems: list[str]) -> tuple[float, float, float] | None:
    """Three numbers (m) as a point, or None with a problem added."""
    if not (isinstance(value, list) and len(value) == 3
            and all(isinstance(c, int | float) and not isinstance(c, bool) for c in value)):
        problems.append(f"{where} must be three numbers (m), found {shown(value)}")
        return None
    return float(value[0]), float(value[1]), float(value[2])


@dataclass(frozen=True)
class BeamCellTask:
    """One beam assembly in the simulated cell: the executive's view of a ``BeamTask``."""

    task: BeamTask
    skill_settings: SkillSettings = SkillSettings()
    observation: str = DEFAULT_OBSERVATION
    """``camera`` or ``ground_truth``."""
    cameras: Placements = CAMERAS
    """Where the cell's cameras stand (a camera run)."""
    source: str = field(default="command line", compare=False)
    """The task file, for the problems found when a run starts."""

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

    def start(self, simulation: SimSettings, seed: int) -> BeamEpisode:
        """A run; one that observes by camera is first checked for cameras that see every beam and peg
        where it starts and ends, each camera some of them (``ConfigError`` naming the task file and
        key ``cameras``, before any world is built; planning alone never needs the cameras)."""
        if self.camera_problems:
            raise ConfigError(self.source, [f"key cameras: {p}" for p in self.camera_problems])
        return BeamEpisode(self, SimWorld(self.task, simulation, seed), seed)

    @cached_property
    def camera_problems(self) -> list[str]:
        """What the cameras do not cover (``CellCameras.coverage_problems``; none for a run by the truth)."""
        if self.observation != "camera":
            return []
        from joinery.domains.beams.perception.camera import (
            CellCameras,  # open3d: loaded only by runs that observe by camera
        )

        return CellCameras(self.task, self.cameras).coverage_problems()

    def write_pddl(self, directory: Path) -> list[Path]:
        return write_pddl(self.task, directory)


class BeamEpisode(EpisodeBase[SimWorld]):
    """One run of a beam task: its cell, the beam skills' context and, for a camera run, the cameras."""

    def __init__(self, cell_task: BeamCellTask, world: SimWorld, seed: int):
        super().__init__(world, cell_task.task, seed)
        self.cell_task = cell_task
        self.task = cell_task.task

    @cached_property
    def cameras(self) -> CameraPoses | None:
        """The camera observer (None: the run reads the simulation's poses)."""
        if self.cell_task.observation != "camera":
            return None
        from joinery.domains.beams.perception.sensing import (
            CameraPoses,  # open3d: loaded only by runs that observe by camera
        )

        return CameraPoses(self.task, self.world.seed, self.cell_task.cameras)

    @cached_property
    def skill_context(self) -> SkillContext:
        belief = self.cameras.believed if self.cameras is not None else None
        return SkillContext(world=self.world, task=self.task, rng=self.rng, settings=self.cell_task.skill_settings,
                            belief=belief)

    def observe(self) -> Start:
        """What the cameras show (``observation: camera``), or the world's poses."""
        return self.cell_task.observer.observe(self.poses(), self.world.gripper_pose(), self.world.held())

    def poses(self) -> dict[str, Pose]:
        """Every beam's and peg's pose as observed."""
        return self.cameras.poses(self.world) if self.cameras is not None else self._true_poses()

    def _true_poses(self) -> dict[str, Pose]:
        return {t: self.world.pose(t) for t in (*self.task.assembly.movable, *self.task.assembly.pegs)}

    def mismatches(self, expected: State, observed: State) -> list[str]:
        return mismatches(expected, observed)

    def needless(self, action: Action) -> str | None:
        if action.name == "push" and misaligned(action.args[1]) not in self.observe().fine:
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

    def inject_fault(self, call: SkillCall, rng: np.random.Generator) -> str | None:
        return faults.perturb(call, self.world, self.task, rng)

    def audit(self) -> dict[str, Any]:
        """The camera observer's estimates against the truth, and the completion the truth shows
        (nothing when the run read the truth)."""
        if self.cell_task.observation != "camera" or "cameras" not in self.__dict__:
            return {}
        assert self.cameras is not None
        truth = self.cell_task.observer.observe(self._true_poses(), self.world.gripper_pose(), self.world.held())
        reached = self.progress(truth.fine)
        return {"pose_estimates": self.cameras.errors.summary(), "truth_completion": round(reached.completion, 3),
                "truth_complete": reached.complete}


@hookimpl
def joinery_register_domains(register: Callable[[Domain], None]) -> None:
    """Register the beam domain."""
    register(BeamDomain())
