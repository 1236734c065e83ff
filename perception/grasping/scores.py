"""Grasp quality criteria (thesis Eq. 4–8), each in [0, 1].

P1 (Eq. 5) rates the contact angles against the friction cone, P2 (Eq. 6) how well
the contact surface was recovered (pSDF σ and surface variation), P3 (Eq. 7) the
product of task functions such as a task model's score or the centre preference T1
(Eq. 8); the grasp score is their weighted sum (Eq. 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from joinery.errors import PerceptionError

FRICTION_CONE = 0.54
"""θ of Eq. 5: the static friction cone's maximum contact angle (rad)."""

MAX_UNCERTAINTY = 0.005
"""c_max of Eq. 6 (m)."""


@dataclass(frozen=True)
class ScoreWeights:
    """Weights of Eq. 4 for contact angles, surface recovery and the task (normalised to sum 1)."""

    contact: float = 0.3
    recovery: float = 0.2
    task: float = 0.5

    def normalised(self) -> tuple[float, float, float]:
        values = np.array([self.contact, self.recovery, self.task], dtype=float)
        if np.any(values < 0) or values.sum() <= 0:
            raise PerceptionError(f"grasp score weights must be non-negative with a positive sum, "
                                  f"got {values.tolist()}")
        contact, recovery, task = (float(v) for v in values / values.sum())
        return contact, recovery, task


def contact_angle_score(pushes: np.ndarray, normals: np.ndarray, cone: float = FRICTION_CONE) -> float:
    """Eq. 5: mean of 1 − (2/θ)|π − αᵢ| over the k contacts, 0 unless every |π − αᵢ| < θ/2.

    αᵢ is the angle between finger i's contact vector ``pushes[i]`` (the direction it
    presses in) and the outward surface normal ``normals[i]``; a finger pressing
    straight into the surface has α = π.
    """
    pushes = np.asarray(pushes, dtype=float)
    normals = np.asarray(normals, dtype=float)
    cosine = np.einsum("ij,ij->i", pushes, normals) / (np.linalg.norm(pushes, axis=1) * np.linalg.norm(normals, axis=1))
    deviation = np.pi - np.arccos(np.clip(cosine, -1.0, 1.0))
    if np.any(deviation >= cone / 2):
        return 0.0
    return float(np.mean(1 - (2 / cone) * deviation))


def surface_variation(points: np.ndarray, neighbours: int = 24) -> np.ndarray:
    """u per point: the smallest eigenvalue of its neighbourhood's covariance over their sum
    (0 on a plane, 1/3 for isotropic scatter)."""
    count = min(neighbours, len(points))
    _, index = cKDTree(points).query(points, k=count)
    local = points[index] - points[index].mean(axis=1, keepdims=True)
    covariance = np.einsum("nki,nkj->nij", local, local) / count
    eigenvalues = np.linalg.eigvalsh(covariance)
    return eigenvalues[:, 0] / np.maximum(eigenvalues.sum(axis=1), 1e-30)


def recovery_score(uncertainty: np.ndarray, variation: np.ndarray, c_max: float = MAX_UNCERTAINTY) -> float:
    """Eq. 6: Π (1 − cᵢ/c_max)(1 − 3uᵢ) over the contacts, 0 if any cᵢ ≥ c_max."""
    uncertainty, variation = np.asarray(uncertainty, dtype=float), np.asarray(variation, dtype=float)
    if np.any(uncertainty >= c_max):
        return 0.0
    return float(np.prod((1 - uncertainty / c_max) * np.clip(1 - 3 * variation, 0.0, 1.0)))


def centre_preference(points: np.ndarray, centre: np.ndarray, farthest: float) -> np.ndarray:
    """Eq. 8 per point: T1 = 2 / (1 + exp(4 |d| / d_max)), d the distance to the object's centre."""
    distance = np.linalg.norm(np.asarray(points, dtype=float) - centre, axis=-1)
    return 2.0 / (1.0 + np.exp(4.0 * distance / farthest))


def task_product(contact_scores: np.ndarray) -> float:
    """Eq. 7 for one grasp: the product over task functions j of Tⱼ, each Tⱼ the geometric
    mean of the function over the k contacts (``contact_scores`` (j, k))."""
    scores = np.clip(np.atleast_2d(np.asarray(contact_scores, dtype=float)), 1e-12, 1.0)
    return float(np.prod(np.exp(np.mean(np.log(scores), axis=1))))


def grasp_score(contact: float, recovery: float, task: float, weights: ScoreWeights) -> float:
    """Eq. 4: the weighted sum of P1, P2 and P3."""
    w1, w2, w3 = weights.normalised()
    return w1 * contact + w2 * recovery + w3 * task
