"""Objects and hands as bodies of a :class:`~joinery.skills.sim.physics.Physics`, for lift tests.

An object becomes one dynamic body whose collision shape is the compound of convex hulls
of its true mesh (:mod:`.decomposition`, cached); its mass is per class and its centre of
mass and principal inertia come from the mesh (:mod:`.mass`). A hand is loaded from its
URDF (:mod:`.hand_urdf`: a hand-only copy when it keeps only some links) as a free body.

Frames: world frame, metres. pybullet reports and resets a body's centre-of-mass frame;
``frame_in_com`` is the object frame (or the hand's base link frame) seen from it, so a
body's own pose is ``physics.pose(name) @ frame_in_com``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from joinery.errors import PerceptionError, SimulationError
from joinery.se3 import Pose
from joinery.skills.sim.physics import Physics

from ..objects import ObjectInstance
from .decomposition import body_file
from .hand_spec import HandSpec
from .hand_urdf import hand_urdf
from .mass import MassProperties, class_mass, mass_properties

LATERAL_FRICTION = 0.8
SPINNING_FRICTION = 0.002


@dataclass(frozen=True)
class ObjectBody:
    """An object in a world: body id, the object frame in the body's centre-of-mass frame,
    the number of convex pieces and the mass properties."""

    uid: int
    frame_in_com: Pose
    pieces: int
    mass: MassProperties


def create_object(physics: Physics, name: str, instance: ObjectInstance, pose: Pose, mass: float | None = None,
                  lateral_friction: float = LATERAL_FRICTION, spinning_friction: float = SPINNING_FRICTION,
                  folder: Path | None = None) -> ObjectBody:
    """``instance`` as the dynamic body ``name`` with its object frame at the world pose ``pose``."""
    path, pieces = body_file(instance.mesh, folder=folder)
    props = mass_properties(instance.mesh, class_mass(instance.object_class) if mass is None else mass)
    bullet = physics.bullet
    shape = bullet.createCollisionShape(bullet.GEOM_MESH, fileName=str(path))
    if shape < 0:
        raise PerceptionError(f"pybullet cannot load the collision shape {path} of {instance.object_class} "
                              f"{instance.index}")
    com = Pose.from_rotation(props.axes, tuple(props.centre))
    inertial_position, inertial_orientation = com.to_pybullet()
    uid = physics.create_body(name, props.mass, shape, -1, pose, baseInertialFramePosition=inertial_position,
                              baseInertialFrameOrientation=inertial_orientation)
    bullet.changeDynamics(uid, -1, localInertiaDiagonal=list(props.moments), lateralFriction=lateral_friction,
                          spinningFriction=spinning_friction, rollingFriction=0.0)
    return ObjectBody(uid, com.inverse(), pieces, props)


@dataclass(frozen=True)
class HandBody:
    """A hand in a world: body id, link index of every link by name (base -1), joint
    indices of ``spec.joints``, the base link frame in the base's centre-of-mass frame, the
    joint limits (J, 2), the joints' velocity limits (J,; 0 when the URDF gives none) and
    the URDF's ``mimic`` couplings (joint, joint it follows, multiplier), which pybullet ignores."""

    uid: int
    links: dict[str, int]
    joints: tuple[int, ...]
    frame_in_com: Pose
    limits: np.ndarray
    speeds: np.ndarray
    mimics: tuple[tuple[int, int, float], ...]


def load_hand(physics: Physics, name: str, spec: HandSpec, pose: Pose, folder: Path | None = None) -> HandBody:
    """The hand as the free body ``name`` with its base link frame at the world pose ``pose``."""
    path = hand_urdf(spec, folder)
    try:
        uid = physics.load_urdf(name, str(path), pose, fixed=False)
    except SimulationError as error:
        raise PerceptionError(f"pybullet cannot load the hand URDF {path}") from error
    bullet = physics.bullet
    links = {bullet.getBodyInfo(uid)[0].decode(): -1}
    by_joint = {}
    for j in range(bullet.getNumJoints(uid)):
        info = bullet.getJointInfo(uid, j)
        links[info[12].decode()] = j
        by_joint[info[1].decode()] = (j, info[8], info[9], info[11])
    if spec.base_link not in links or links[spec.base_link] != -1:
        raise PerceptionError(f"{path}: hand {spec.name}'s base link {spec.base_link} is not the URDF's root")
    unknown = [j for j in spec.joints if j not in by_joint] + [t for t in spec.touch_links if t not in links]
    if unknown:
        raise PerceptionError(f"{path}: hand {spec.name} names joints or links {unknown} the URDF lacks")
    mimics = []
    for joint in ET.parse(path).getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and joint.get("name") in by_joint and mimic.get("joint") in by_joint:
            mimics.append((by_joint[joint.get("name")][0], by_joint[mimic.get("joint")][0],
                           float(mimic.get("multiplier", 1.0))))
    local = bullet.getDynamicsInfo(uid, -1)
    inertial = Pose.from_quaternion(local[3], local[4])
    return HandBody(uid, links, tuple(by_joint[j][0] for j in spec.joints), inertial.inverse(),
                    np.array([by_joint[j][1:3] for j in spec.joints]),
                    np.array([max(0.0, by_joint[j][3]) for j in spec.joints]), tuple(mimics))
