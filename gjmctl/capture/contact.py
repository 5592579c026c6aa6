"""Compliant contact between the hand and the target: a spring–damper with Coulomb friction.

The hand's collision shape is the one its URDF puts on the controlled frame's link (the
bundled ``sixdof_hand``: a 5 cm fingertip sphere), or a sphere of a given radius about the
controlled frame; the target's is its own box or cylinder. coal (Pinocchio's collision
library) gives their signed distance d and nearest points; while they overlap (d < 0) the
hand takes, at the midpoint of the nearest points, the force (docs/theory.md#compliant-contact)

    f_n = max(0, k δ − c n·u),   δ = −d,
    f_t = −μ f_n u_t / √(|u_t|² + ε²),   F = f_n n + f_t,

with n the normal from the target to the hand, u the hand point's velocity relative to the
target's (:meth:`CaptureScene.point_jacobian`), u_t its tangential part, and the target
takes −F. The normal force never pulls; below the slip speed ε the friction grows linearly
with the sliding speed (Coulomb's law smoothed so the steps can resolve it). The joint force
the pair exerts is ``Jᵀ F``: internal to the scene, it leaves the momentum unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from gjmctl.capture.scene import CaptureScene
from gjmctl.exceptions import ModelError
from gjmctl.robot import Robot


@dataclass(frozen=True)
class ContactLaw:
    """The spring–damper and friction of the contact (module doc).

    Attributes:
        stiffness: k [N/m].
        damping: c [N·s/m].
        friction: Coulomb's μ.
        slip: ε [m/s], the sliding speed below which friction is not yet at μ f_n.
    """

    stiffness: float
    damping: float
    friction: float
    slip: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("stiffness", "damping", "friction", "slip"):
            value = getattr(self, name)
            positive = name in ("stiffness", "slip")
            if not (np.isfinite(value) and (value > 0.0 if positive else value >= 0.0)):
                sign = "positive" if positive else "nonnegative"
                raise ModelError(f"contact {name} must be finite and {sign}, got {value!r}")


#: The Tohoku debris-capture contact (Uchida, Uno, Yoshida, arXiv 2405.00943):
#: k = 1000 N/m, c = 20 N·s/m, μ = 0.3.
TOHOKU = ContactLaw(stiffness=1000.0, damping=20.0, friction=0.3)


class ContactForce(NamedTuple):
    """The contact at one state."""

    point: np.ndarray
    """Where the force acts: the midpoint of the nearest points, inertial frame [m]."""
    normal: np.ndarray
    """n, from the target towards the hand (unit)."""
    depth: float
    """δ = −d, how far the shapes overlap [m] (negative: apart)."""
    force: np.ndarray
    """F on the hand, inertial frame, shape (3,) [N]; zero while apart."""
    relative: np.ndarray
    """u, the hand point's velocity relative to the target's there [m/s]; NaN while apart."""


class CompliantContact:
    """The hand's collision shape against the target's, by a :class:`ContactLaw` (module doc).

    Args:
        scene: The robot and the target.
        law: The contact's spring, damper and friction.
        hand_radius: A sphere of this radius about the hand's controlled frame [m]; by
            default the collision shape the robot's URDF puts on the controlled frame's link
            (the bundled ``sixdof_hand`` has a 5 cm sphere there).

    Raises:
        ModelError: ``hand_radius`` is not positive, or it is not given and the URDF has
            not exactly one collision shape on the controlled frame's link.
    """

    def __init__(
        self, scene: CaptureScene, law: ContactLaw, hand_radius: float | None = None
    ) -> None:
        self.scene, self.law = scene, law
        robot = scene.robot
        frame = robot.model.frames[robot.frame_id]
        if hand_radius is None:
            self.hand_shape, self.hand_joint, self.hand_in_joint = _urdf_hand(robot)
        elif np.isfinite(hand_radius) and hand_radius > 0.0:
            self.hand_shape = coal.Sphere(float(hand_radius))
            self.hand_joint, self.hand_in_joint = frame.parentJoint, frame.placement
        else:
            raise ModelError(f"the hand's radius must be positive [m], got {hand_radius!r}")
        self.target_shape = scene.target.collision_shape()

    def at(self, q: np.ndarray, v: np.ndarray) -> ContactForce:
        """The contact at the state (q, v) (module doc)."""
        return self._touch(q, v)[0]

    def joint_force(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ContactForce]:
        """Jᵀ F, the generalized force of the contact, shape (nv,), and the contact."""
        contact, jacobian = self._touch(q, v)
        if jacobian is None or not contact.force.any():
            return np.zeros(self.scene.model.nv), contact
        return jacobian.T @ contact.force, contact

    def _touch(self, q: np.ndarray, v: np.ndarray) -> tuple[ContactForce, np.ndarray | None]:
        """The contact and, while the shapes overlap, J at its point (None while apart)."""
        scene, law = self.scene, self.law
        pin.framesForwardKinematics(scene.model, scene.data, q)
        hand = scene.data.oMi[self.hand_joint] * self.hand_in_joint
        target = scene.data.oMf[scene.target_frame]
        result = coal.DistanceResult()
        distance = coal.distance(
            self.hand_shape,
            coal.Transform3s(hand.rotation, hand.translation),
            self.target_shape,
            coal.Transform3s(target.rotation, target.translation),
            coal.DistanceRequest(),
            result,
        )
        point = 0.5 * (result.getNearestPoint1() + result.getNearestPoint2())
        normal = -np.asarray(result.normal)  # coal's runs from the hand into the target
        if distance >= 0.0:
            return ContactForce(point, normal, -distance, np.zeros(3), np.full(3, np.nan)), None
        jacobian = self.scene.point_jacobian(q, point)
        relative = jacobian @ v
        approach = float(normal @ relative)
        pushing = max(0.0, law.stiffness * -distance - law.damping * approach)
        sliding = relative - approach * normal
        speed = np.sqrt(sliding @ sliding + law.slip**2)
        force = pushing * normal - law.friction * pushing * sliding / speed
        return ContactForce(point, normal, -distance, force, relative), jacobian


def _urdf_hand(robot: Robot) -> tuple[coal.CollisionGeometry, int, pin.SE3]:
    """The URDF's one collision shape on the controlled frame's link.

    Returns:
        The shape, its parent joint and its placement in that joint.
    """
    geometry = pin.buildGeomFromUrdfString(robot.model, robot.urdf_xml, pin.GeometryType.COLLISION)
    on_hand = [
        shape
        for shape in geometry.geometryObjects
        if robot.model.frames[shape.parentFrame].name == robot.frame_name
    ]
    if len(on_hand) != 1:
        raise ModelError(
            f"robot {robot.name!r} has {len(on_hand)} collision shapes on its hand "
            f"{robot.frame_name!r}, not one: give hand_radius, or a model whose hand link has "
            "one <collision> (the bundled 'sixdof_hand')"
        )
    return on_hand[0].geometry, on_hand[0].parentJoint, on_hand[0].placement
