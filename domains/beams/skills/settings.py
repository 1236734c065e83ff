"""The beam skills' settings: the arm's, the force thresholds of insertions and the fastening search."""

from __future__ import annotations

from dataclasses import dataclass

from joinery.domains.beams.cell.scene import PROFILE
from joinery.skills.arm import ArmSettings


@dataclass(frozen=True)
class SkillSettings(ArmSettings):
    """The arm's settings and the beam skills' force thresholds and fastening search."""

    ready_gap: float = PROFILE
    """A beam fits between the fingers of a free hand."""
    contact_stop: float = 40.0
    """An insertion stops when the contact force on the beam exceeds this (N)."""
    compliance: float = 4000.0
    """Stiffness of the admittance that yields to contact during insertions (N/m)."""
    compliance_limit: float = 0.004
    """Largest yield of that admittance (m)."""
    spiral_pitch: float = 0.0007
    """Growth of the fastening spiral per turn (m)."""
    spiral_speed: float = 0.006
    """Tangential speed along the spiral (m/s)."""
    spiral_radius: float = 0.004
    """The search gives up beyond this radius (m)."""
    press_force: float = 3.0
    """Force the peg keeps on the surface while searching (N)."""
    peg_depth: float = 0.018
    """Depth a fastened peg must reach below the beams' top surface (m)."""

    def placed(self, distance: float, angle: float) -> bool:
        """A pose error (m, rad) small enough for a beam to count as placed."""
        return distance <= self.position_tolerance and angle <= self.angle_tolerance
