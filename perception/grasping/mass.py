"""Mass properties of an object from its mesh: mass per class, centre of mass and principal
inertia at uniform density (object frame, metres, kilograms; overlaps of solids count twice)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import Mesh

OBJECT_MASS: dict[str, float] = {"screwdriver": 0.12, "cup": 0.3, "hammer": 0.6, "spoon": 0.05,
                                 "brush": 0.12, "dustpan": 0.3}
"""Mass (kg) of an object of each class; other classes get :data:`DEFAULT_MASS`."""
DEFAULT_MASS = 0.2


def class_mass(object_class: str) -> float:
    """The mass (kg) of an object of ``object_class``."""
    return OBJECT_MASS.get(object_class, DEFAULT_MASS)


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass (3,) and principal axes (3, 3: columns, a rotation) in the
    object frame, principal moments of inertia (3,) about the centre of mass (kg m²)."""

    mass: float
    centre: np.ndarray
    axes: np.ndarray
    moments: np.ndarray


def mass_properties(mesh: Mesh, mass: float) -> MassProperties:
    """Uniform-density mass properties of the mesh's solids (their volumes added up)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, i]] for i in range(3))
    volumes = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6
    volume = volumes.sum()
    centre = (volumes[:, None] * (a + b + c)).sum(axis=0) / 4 / volume
    s = a + b + c
    second = (volumes[:, None, None] / 20 * (np.einsum("ni,nj->nij", a, a) + np.einsum("ni,nj->nij", b, b)
                                             + np.einsum("ni,nj->nij", c, c) + np.einsum("ni,nj->nij", s, s))).sum(0)
    second = (second - volume * np.outer(centre, centre)) * mass / volume
    inertia = np.trace(second) * np.eye(3) - second
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return MassProperties(mass, centre, axes, np.maximum(moments, 1e-9))
