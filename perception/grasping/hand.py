"""A hand for grasp synthesis (thesis 4.6.4): a URDF's kinematic tree and collision shapes in numpy.

The hand's frame ("base frame") is the frame of ``spec.base_link``; its links and collision
shapes are read from the URDF by :mod:`._urdf` (shapes: :mod:`._shapes`). Forward
kinematics (:mod:`._kinematics`) is vectorised over configurations, and so is the contact
test of Algorithm 1: a cloud point touches a link when it lies inside one of the link's
collision shapes. Lengths in metres, angles in radians; poses inside the hand (link poses,
the base pose of :meth:`Hand.lowest_z`) are 4x4 homogeneous matrices, batched where many
configurations are handled at once.
"""

from __future__ import annotations

import logging
from functools import cached_property
from pathlib import Path

import numpy as np

from joinery.errors import PerceptionError

from ._kinematics import Joint, link_poses
from ._shapes import Shape
from ._urdf import read_hand
from .hand_spec import HandSpec, load_hand_spec

log = logging.getLogger(__name__)


class Hand:
    """A hand of a :class:`HandSpec`: kinematics and collision shapes of its URDF, in numpy.

    Joint positions ``q`` are (J,) or (S, J) in the order of ``spec.joints``; poses are in the
    base frame (``spec.base_link``) unless said otherwise.
    """

    def __init__(self, spec: HandSpec, links: tuple[str, ...], joints: tuple[Joint, ...],
                 shapes: dict[str, tuple[Shape, ...]], limits: np.ndarray):
        self._spec, self._links, self._joints, self._shapes, self._limits = spec, links, joints, shapes, limits

    @classmethod
    def load(cls, name_or_path: str | Path) -> Hand:
        """A shipped hand by name (``panda``, ``three_finger``) or a hand YAML file."""
        return cls.from_spec(load_hand_spec(name_or_path))

    @classmethod
    def from_spec(cls, spec: HandSpec) -> Hand:
        """Read the spec's URDF (:func:`._urdf.read_hand`): keep the hand's links, check the spec
        against them; raises PerceptionError naming the URDF and the element."""
        tree = read_hand(spec)
        hand = cls(spec, tree.links, tree.joints, tree.shapes, tree.limits)
        log.info("hand %s: %d links (%d with collision shapes), %d actuated joints from %s", spec.name,
                 len(tree.links), len(hand.collision_links), len(spec.joints), spec.urdf.name)
        return hand

    # ------------------------------------------------------------------ description

    @property
    def spec(self) -> HandSpec:
        return self._spec

    @property
    def links(self) -> tuple[str, ...]:
        """The hand's links, base link first, parents before children."""
        return self._links

    @property
    def collision_links(self) -> tuple[str, ...]:
        """The links with collision shapes (the touch links and e.g. the palm)."""
        return tuple(name for name in self._links if self._shapes[name])

    @property
    def limits(self) -> np.ndarray:
        """Lower and upper limit of each actuated joint (J, 2); ±inf for continuous joints."""
        return self._limits.copy()

    def link_vertices(self, link: str) -> np.ndarray:
        """Boundary points of the link's collision shapes (V, 3) in the link frame, for drawing:
        hull vertices, box corners, cylinder rims, sphere great circles; (0, 3) without shapes."""
        shapes = self._link_shapes(link, need_shapes=False)
        return np.concatenate([s.outline() for s in shapes]) if shapes else np.zeros((0, 3))

    # ------------------------------------------------------------------ kinematics

    def joint_positions(self, eigengrasp: int, amplitudes: float | np.ndarray) -> np.ndarray:
        """q = open + a · e for amplitudes a (scalar or (S,)), clipped to the limits: (J,) or (S, J)."""
        if not 0 <= eigengrasp < len(self._spec.eigengrasps):
            raise PerceptionError(f"hand {self._spec.name!r} has {len(self._spec.eigengrasps)} eigengrasp(s), "
                                  f"not {eigengrasp}")
        q = self._spec.joint_positions(eigengrasp, amplitudes)
        return np.clip(q, self._limits[:, 0], self._limits[:, 1])

    def link_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Each link's pose (4, 4) in the base frame at joint positions q (J,)."""
        return {name: pose[0] for name, pose in self.link_poses_batch(np.asarray(q, dtype=float)[None]).items()}

    def link_poses_batch(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Each link's pose (S, 4, 4) in the base frame at S joint configurations q (S, J)."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != len(self._spec.joints):
            raise PerceptionError(f"hand {self._spec.name!r}: joint positions must be (S, {len(self._spec.joints)}),"
                                  f" got {q.shape}")
        return link_poses(self._spec.base_link, self._joints, q)

    def primary_contact(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The primary link's pad point and outward pad normal in the base frame at q:
        (3,) and (3,) for q (J,), (S, 3) and (S, 3) for q (S, J)."""
        q = np.asarray(q, dtype=float)
        pose = self.link_poses_batch(np.atleast_2d(q))[self._spec.primary_link]
        point = pose[:, :3, :3] @ self._spec.primary_point + pose[:, :3, 3]
        normal = pose[:, :3, :3] @ self._spec.primary_normal
        return (point[0], normal[0]) if q.ndim == 1 else (point, normal)

    # ------------------------------------------------------------------ contact

    def touching(self, link: str, points: np.ndarray, poses: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points lie inside the link's collision shapes at each of S link poses: (S, N) bool.

        ``points`` (N, 3) or (S, N, 3) in the base frame; ``poses`` (S, 4, 4) the link's poses in the
        base frame (from :meth:`link_poses_batch`). ``margin`` (m) grows every shape (for boxes and
        hulls each face plane moves out by it); the boundary counts as inside.
        """
        shapes = self._link_shapes(link)
        poses = np.asarray(poses, dtype=float)
        points = np.asarray(points, dtype=float)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4) or points.shape[-1:] != (3,) or points.ndim not in (2, 3) \
                or (points.ndim == 3 and len(points) != len(poses)):
            raise PerceptionError(f"touching({link!r}): points must be (N, 3) or (S, N, 3) and poses (S, 4, 4), "
                                  f"got {points.shape} and {poses.shape}")
        rotations, shifts = poses[:, :3, :3], poses[:, :3, 3]
        inside = np.zeros((len(poses), points.shape[-2]), dtype=bool)
        for piece in shapes:
            # first the shape's bounding sphere, in the base frame, without moving every point
            centres = rotations @ piece.centre + shifts
            if points.ndim == 2:
                gap = (np.einsum("ij,ij->i", points, points)[None] - 2 * centres @ points.T
                       + np.einsum("ij,ij->i", centres, centres)[:, None])
            else:
                gap = np.sum((points - centres[:, None]) ** 2, axis=2)
            pose_index, point_index = np.nonzero((gap <= (piece.bound + margin) ** 2 + 1e-12) & ~inside)
            if not pose_index.size:
                continue
            chosen = points[point_index] if points.ndim == 2 else points[pose_index, point_index]
            # p_link = Rᵀ (p − t), written for row vectors: (p − t) R
            local = np.einsum("ki,kij->kj", chosen - shifts[pose_index], rotations[pose_index])
            inside[pose_index, point_index] = piece.contains(local, margin)
        return inside

    def _link_shapes(self, link: str, need_shapes: bool = True) -> tuple[Shape, ...]:
        if link not in self._shapes:
            raise PerceptionError(f"hand {self._spec.name!r} has no link {link!r} (links: {', '.join(self._links)})")
        if need_shapes and not self._shapes[link]:
            raise PerceptionError(f"hand {self._spec.name!r}: link {link!r} has no collision geometry")
        return self._shapes[link]

    # ------------------------------------------------------------------ extent

    def reach(self) -> float:
        """A radius (m) about the primary pad point holding every collision shape at every amplitude
        of every eigengrasp (sampled at 4 × closing_steps + 1 amplitudes), both when the base stays
        where the open hand was placed and when the base follows so that the pad stays put."""
        return self._reach

    @cached_property
    def _reach(self) -> float:
        amplitudes = np.linspace(0.0, 1.0, 4 * self._spec.closing_steps + 1)
        radius = 0.0
        for eigengrasp in range(len(self._spec.eigengrasps)):
            q = self.joint_positions(eigengrasp, amplitudes)
            poses = self.link_poses_batch(q)
            pads, _ = self.primary_contact(q)
            for centre in (pads, np.broadcast_to(pads[0], pads.shape)):
                for link in self.collision_links:
                    pose = poses[link]
                    local = np.einsum("sji,sj->si", pose[:, :3, :3], centre - pose[:, :3, 3])
                    for piece in self._shapes[link]:
                        radius = max(radius, float(piece.farthest(local).max()))
        return radius

    def lowest_z(self, base_pose: np.ndarray, q: np.ndarray) -> float:
        """The lowest world z (m) of any collision shape with the base at ``base_pose`` (4, 4, world)
        and joint positions q (J,): hull vertices, box corners, cylinder rims, sphere bottoms."""
        poses = self.link_poses(q)
        lowest = np.inf
        for link in self.collision_links:
            world = np.asarray(base_pose, dtype=float) @ poses[link]
            down = -world[2, :3][None]  # world −z in the link frame: rows of Rᵀ
            for piece in self._shapes[link]:
                lowest = min(lowest, world[2, 3] - float(piece.support(down)[0]))
        return float(lowest)
