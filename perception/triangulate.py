"""Closed-form midpoint triangulation of n rays (thesis Eq. 2) with rejection of wrong views.

The point closest to rays Aᵢ + t Bᵢ (unit Bᵢ) in the least-squares sense solves
C P = Σ (I − BᵢBᵢᵀ) Aᵢ with C = n I − B Bᵀ, i.e.
P = C⁻¹ Σ Aᵢ − C⁻¹ Σ BᵢBᵢᵀ Aᵢ, which is Eq. 2 of the thesis (Ramalingam et al.)
written with C⁻¹ = (1/n)(I + B Bᵀ C⁻¹).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joinery.errors import PerceptionError

MIN_CONDITION = 1e-6
"""Smallest eigenvalue of C per ray below which the rays count as parallel."""


@dataclass(frozen=True)
class Triangulation:
    """The point (3,), the rays used (indices into the input) and each input ray's distance to the point."""

    point: np.ndarray
    inliers: tuple[int, ...]
    distances: np.ndarray


def midpoint(origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Eq. 2: the point nearest to all rays (origins and directions (n, 3), n >= 2)."""
    origins, directions = np.asarray(origins, dtype=float), np.asarray(directions, dtype=float)
    if len(origins) < 2:
        raise PerceptionError(f"triangulation needs at least two rays, got {len(origins)}")
    b = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    n = len(b)
    c = n * np.eye(3) - b.T @ b
    if np.linalg.eigvalsh(c)[0] < MIN_CONDITION * n:
        raise PerceptionError(f"the {n} rays are (nearly) parallel: their midpoint is undetermined")
    projected = origins - b * np.einsum("ij,ij->i", b, origins)[:, None]
    return np.linalg.solve(c, projected.sum(axis=0))


def ray_distances(point: np.ndarray, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Distance from a point to each ray's line."""
    b = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    offset = point - origins
    return np.linalg.norm(offset - b * np.einsum("ij,ij->i", offset, b)[:, None], axis=1)


def triangulate(origins: np.ndarray, directions: np.ndarray, tolerance: float = 0.01) -> Triangulation:
    """Midpoint of the rays after dropping, one at a time while more than two remain, the ray
    farthest (beyond ``tolerance`` metres) from the midpoint of the others: one wrong view
    does not move the point."""
    origins, directions = np.asarray(origins, dtype=float), np.asarray(directions, dtype=float)
    kept = list(range(len(origins)))
    while len(kept) > 2:
        leave_one_out = []
        for i in kept:
            rest = [j for j in kept if j != i]
            try:
                others = midpoint(origins[rest], directions[rest])
            except PerceptionError:
                leave_one_out.append(0.0)
                continue
            leave_one_out.append(float(ray_distances(others, origins[[i]], directions[[i]])[0]))
        worst = int(np.argmax(leave_one_out))
        if leave_one_out[worst] <= tolerance:
            break
        kept.pop(worst)
    point = midpoint(origins[kept], directions[kept])
    return Triangulation(point, tuple(kept), ray_distances(point, origins, directions))
