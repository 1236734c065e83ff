"""How to simulate a run: the one settings value of the physics, the control loop and the GIF.

A task file's ``simulation`` section is read into it (``executive.config``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from annotated_types import Ge, Gt


@dataclass(frozen=True)
class SimSettings:
    """Physics step (s), control rate (Hz), solver iterations, GIF camera and limits (simulated s)."""

    gui: bool = False
    """Open the pybullet GUI (needs a display)."""
    time_step: Annotated[float, Gt(0)] = 1.0 / 240.0
    """Simulated seconds per physics step."""
    control_rate: Annotated[float, Gt(0)] = 120.0
    """Skill control periods per simulated second; each period is a whole number of physics steps.
    120 Hz (two physics steps a period) builds D1 the same as 240 Hz in half the wall time: every
    period costs a tree tick, an IK solution and the skills' own work."""
    solver_iterations: Annotated[int, Gt(0)] = 50
    robot_visuals: Literal["meshes", "hulls"] = "meshes"
    """How the Panda looks: its visual meshes, or its collision hulls (the GIF's copy of the
    world always draws the hulls: 58–62 ms a frame of the beam cell instead of 94–108)."""
    gif: bool = True
    """Record a GIF of the run from the fixed camera."""
    frame_every: Annotated[float, Gt(0)] = 0.5
    """Simulated seconds between GIF frames."""
    frame_width: Annotated[int, Gt(0)] = 480
    frame_height: Annotated[int, Gt(0)] = 360
    """Size of the GIF's frames (pixels)."""
    sim_time_limit: Annotated[float, Gt(0)] = 1800.0
    """Simulated seconds before the run is stopped."""
    finger_gap: Annotated[float, Ge(0)] = 0.032
    """Finger gap of the Panda at the start (m)."""
    input_jitter: Annotated[float, Ge(0)] = 0.0
    """Uniform lateral noise (m) on where things are presented, drawn from the seed."""
    camera_target: tuple[float, float, float] = (0.25, 0.0, 0.0)
    """The GIF camera looks at this point (m) from ``camera_distance`` (m), ``camera_yaw`` and
    ``camera_pitch`` (degrees): by default from beyond the assembly area, towards the input
    area and the robot, so both areas and the beam on its way between them are in view."""
    camera_distance: Annotated[float, Gt(0)] = 1.75
    camera_yaw: float = 0.0
    camera_pitch: float = -60.0

    def __post_init__(self) -> None:
        steps = 1.0 / (self.control_rate * self.time_step)
        if steps < 1 - 1e-9 or abs(steps - round(steps)) > 1e-6:
            raise ValueError(f"a control period must be a whole number of physics steps "
                             f"(time_step {self.time_step} s, control_rate {self.control_rate} Hz: {steps:g} steps)")

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return max(1, round(1.0 / (self.control_rate * self.time_step)))

    @property
    def control_period(self) -> float:
        """Simulated seconds per control period."""
        return self.substeps * self.time_step
