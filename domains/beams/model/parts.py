"""Joint part types of the RAMP kit and what each implies for assembly."""

from __future__ import annotations

from enum import Enum


class Sex(Enum):
    """Which side of a connection a joint can take."""

    MALE = "male"  #: goes into (or through) a female joint
    FEMALE = "female"  #: receives a male joint


class PartType(Enum):
    """A joint part type as written in the beam-set XML ``part`` attribute.

    ``offset_mm`` is the distance from the joint's peg hole to the end of the
    adjacent link (middle joints have it on both sides).
    """

    IN_M_END = "in-m-end"  #: male end, inserted square into a female joint
    IN_M_END_FEET = "in-m-end-feet"  #: male end with feet; same fit as in-m-end
    IN_F_END = "in-f-end"  #: female end socket
    IN_F = "in-f"  #: female socket in the middle of a beam
    THRU_M = "thru-m"  #: middle of a beam that passes through a female joint
    THRU_F = "thru-f"  #: middle female joint another beam ends in or passes through
    ANGLE_F = "angle-f"  #: middle female joint admitting any in-plane angle
    ANGLE_M_END = "angle-m-end"  #: male end inserted square and then rotated

    @property
    def offset_mm(self) -> float:
        return _OFFSETS_MM[self]

    @property
    def sex(self) -> Sex:
        return Sex.MALE if self in _MALE else Sex.FEMALE

    @property
    def is_end(self) -> bool:
        """End joints sit at a beam's first or last position in the chain."""
        return self in _END

    @property
    def passes_through(self) -> bool:
        """A male middle joint: its beam passes through the female joint."""
        return self is PartType.THRU_M

    @property
    def any_angle(self) -> bool:
        """The joint admits a connection at any in-plane angle."""
        return self in (PartType.ANGLE_F, PartType.ANGLE_M_END)


_OFFSETS_MM = {
    PartType.IN_M_END: 8.6,
    PartType.IN_M_END_FEET: 8.6,
    PartType.IN_F_END: 23.2,
    PartType.IN_F: 17.6,
    PartType.THRU_M: 17.6,
    PartType.THRU_F: 17.6,
    PartType.ANGLE_F: 33.0,
    PartType.ANGLE_M_END: 8.0,
}
_MALE = {PartType.IN_M_END, PartType.IN_M_END_FEET, PartType.THRU_M, PartType.ANGLE_M_END}
_END = {PartType.IN_M_END, PartType.IN_M_END_FEET, PartType.IN_F_END, PartType.ANGLE_M_END}
