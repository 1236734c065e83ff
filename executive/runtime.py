"""Everything a run's behaviours share: the task, its episode, skills, record and options."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from joinery.domains.api import Episode, Task, World
from joinery.planners.pipeline import PlanOptions
from joinery.skills.registry import SkillRegistry

from .faults import FaultInjector
from .record import RunRecord
from .recording import Recorder

REPEATS = 3
"""A skill failing with the same message this many times in a run stops it (``Runtime.failed``)."""


@dataclass
class Runtime:
    """Handed to every behaviour's ``setup``; mutable run statistics live here too."""

    domain: str
    task: Task
    episode: Episode
    skills: SkillRegistry
    record: RunRecord
    options: PlanOptions
    faults: FaultInjector
    progress: Callable[[str], None] = lambda text: None
    origin: str = ""
    """The task domain and the plugin and distribution it comes from, for messages."""
    recorder: Recorder | None = None
    """Takes the GIF's frames (None: no GIF)."""
    frame_every: float = 0.5
    """Simulated seconds between two frames."""
    started: float = field(default_factory=time.monotonic)
    completion: list[tuple[float, float]] = field(default_factory=list)
    failures: dict[str, int] = field(default_factory=dict)
    actions_executed: int = 0
    replans: int = 0
    plans_failed: int = 0
    pending_replan: str | None = None
    """Why the next planning attempt is a replan (set when an action or a plan fails)."""
    last_failure: str | None = None
    repeats: Counter[str] = field(default_factory=Counter)
    """How often each skill failure (the action and its message, word for word) has been met."""
    given_up: str | None = None
    """Why no replan is tried any more (a skill failure met ``REPEATS`` times); None: replans go on."""
    internal_errors: int = 0
    """Failures of the executive's own machinery (a planner that raised): the run's status is error."""
    _next_frame: float = 0.0

    @property
    def world(self) -> World:
        """The episode's world."""
        return self.episode.world

    def wall(self) -> float:
        """Wall-clock seconds since the run started."""
        return time.monotonic() - self.started

    def step_world(self) -> None:
        """One control period of simulation, capturing GIF frames on schedule."""
        self.world.step()
        if self.recorder is not None and self.world.time >= self._next_frame:
            self.recorder.capture(self.world)
            self._next_frame = self.world.time + self.frame_every

    def event(self, kind: str, **fields: Any) -> None:
        self.record.event(kind, **fields)

    def failed(self, why: str, repeatable: bool = False) -> None:
        """Something failed that sends the tree round again: the next plan is a replan. A
        ``repeatable`` failure (a skill's) met word for word ``REPEATS`` times is deterministic:
        replanning does not change it, so the run stops (``given_up``)."""
        self.pending_replan = self.last_failure = why
        if repeatable:
            self.repeats[why] += 1
            if self.repeats[why] >= REPEATS:
                self.given_up = self.last_failure = f"stopped replanning, the same failure {REPEATS} times: {why}"

    def note_completion(self, completion: float) -> None:
        """Add a point to the completion-over-time curve when completion changed."""
        if not self.completion or self.completion[-1][1] != completion:
            self.completion.append((self.world.time, completion))
