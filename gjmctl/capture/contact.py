"""Compliant contact between the hand and the target: a spring–damper with Coulomb friction.

The hand's collision shapes are those its URDF puts on the controlled frame's link (the
bundled ``sixdof_hand``: a 5 cm fingertip sphere; a palm and fingers are several), or a
sphere of a given radius about the controlled frame; the target's is its own box or cylinder.
For each hand shape coal (Pinocchio's collision library) gives the signed distance d to the
target and the nearest points; while they overlap (d < 0) the hand takes, at the midpoint
of the nearest points, the force (docs/theory.md#compliant-contact)

    f_n = max(0, k δ − c n·u),   δ = −d,
    f_t = −μ f_n u_t / √(|u_t|² + ε²),   F = f_n n + f_t,

with n the normal from the target to the hand, u the hand point's velocity relative to the
target's (:meth:`CaptureScene.point_jacobian`), u_t its tangential part, and the target
takes −F. The normal force never pulls; below the slip speed ε the friction grows linearly
with the sliding speed (Coulomb's law smoothed so the steps can resolve it). The joint force
of the pairs is ``Σ Jᵢᵀ Fᵢ``: internal to the scene, it leaves the momentum unchanged.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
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
    """The contact at one state: of the hand shape nearest the target (deepest in it)."""

    point: np.ndarray
    """Where its force acts: the midpoint of the nearest points, inertial frame [m]."""
    normal: np.ndarray
    """n, from the target towards the hand (unit)."""
    depth: float
    """δ = −d, how far the shapes overlap [m] (negative: apart)."""
    force: np.ndarray
    """F on the hand, inertial frame, shape (3,) [N], the sum over the hand's shapes; zero
    while apart."""
    relative: np.ndarray
    """u, the hand point's velocity relative to the target's there [m/s]; NaN while apart."""


class HandShape(NamedTuple):
    """One collision shape of the hand, on the joint that carries it."""

    shape: coal.CollisionGeometry
    joint: int
    """The model's joint the shape moves with."""
    placement: pin.SE3
    """The shape's placement in that joint's frame."""


class CompliantContact:
    """The hand's collision shape against the target's, by a :class:`ContactLaw` (module doc).

    Args:
        scene: The robot and the target.
        law: The contact's spring, damper and friction.
        hand_radius: A sphere of this radius about the hand's controlled frame [m]; by
            default the collision shapes the robot's URDF puts on the hands' links (the
            bundled ``sixdof_hand`` has a 5 cm sphere there).
        hands: The frames whose links' URDF shapes touch the target; by default the
            robot's controlled frame (the bundled ``dualarm``'s cage: both its hands).

    Raises:
        ModelError: ``hand_radius`` is not positive, or it is not given and the URDF has
            no collision shape on a hand's link.
    """

    def __init__(
        self,
        scene: CaptureScene,
        law: ContactLaw,
        hand_radius: float | None = None,
        hands: tuple[str, ...] | None = None,
    ) -> None:
        self.scene, self.law = scene, law
        robot = scene.robot
        frame = robot.model.frames[robot.frame_id]
        if hand_radius is None:
            self.hand_shapes = sum(
                (_urdf_hand(robot, name) for name in hands or (robot.frame_name,)), ()
            )
        elif np.isfinite(hand_radius) and hand_radius > 0.0:
            sphere = coal.Sphere(float(hand_radius))
            self.hand_shapes = (HandShape(sphere, frame.parentJoint, frame.placement),)
        else:
            raise ModelError(f"the hand's radius must be positive [m], got {hand_radius!r}")
        self.target_shape = scene.target.collision_shape()
        self._bounds = _Bounds(self.hand_shapes, self.target_shape)
        self._request = coal.DistanceRequest()

    def at(self, q: np.ndarray, v: np.ndarray) -> ContactForce:
        """The contact at the state (q, v) (module doc): of the hand shape nearest the target."""
        pin.framesForwardKinematics(self.scene.model, self.scene.data, q)
        _, total, nearest = self._sum(q, v, self.hand_shapes, report=True)
        return nearest._replace(force=total)

    def joint_force(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Σ Jᵢᵀ Fᵢ, the generalized force of the contact, shape (nv,), and F on the hand [N].

        Only the shapes whose bounding boxes the target's bounding sphere reaches are
        measured (:class:`_Bounds`); the others are apart and push with no force.
        """
        data = self.scene.data
        pin.framesForwardKinematics(self.scene.model, data, q)
        centre = data.oMf[self.scene.target_frame].translation
        near = [self.hand_shapes[i] for i in self._bounds.near(data, centre)]
        pushed, total, _ = self._sum(q, v, near, report=False)
        return pushed, total

    def _sum(
        self, q: np.ndarray, v: np.ndarray, shapes: Sequence[HandShape], report: bool
    ) -> tuple[np.ndarray, np.ndarray, ContactForce | None]:
        """Σ Jᵢᵀ Fᵢ over ``shapes``, their total force, and (``report``) the nearest's contact.

        The scene's frame placements are those of ``q``.
        """
        pushed, total, nearest = np.zeros(self.scene.model.nv), np.zeros(3), None
        for shape in shapes:
            touch = self._touch(shape, q, v, report)
            if touch is None:  # apart, not reported
                continue
            contact, jacobian = touch
            if jacobian is not None and contact.force.any():
                pushed += jacobian.T @ contact.force
                total += contact.force
            if report and (nearest is None or contact.depth > nearest.depth):
                nearest = contact
        return pushed, total, nearest

    def _touch(
        self, hand_shape: HandShape, q: np.ndarray, v: np.ndarray, report: bool
    ) -> tuple[ContactForce, np.ndarray | None] | None:
        """One hand shape's contact and, while it overlaps, J at its point (None while apart).

        Apart, the contact (its nearest points and gap) only where ``report``; else ``None``.
        The scene's frame placements are those of ``q``.
        """
        scene, law = self.scene, self.law
        hand = scene.data.oMi[hand_shape.joint] * hand_shape.placement
        target = scene.data.oMf[scene.target_frame]
        result = coal.DistanceResult()
        placed = (
            hand_shape.shape,
            coal.Transform3s(hand.rotation, hand.translation),
            self.target_shape,
            coal.Transform3s(target.rotation, target.translation),
        )
        distance = coal.distance(*placed, self._request, result)
        if distance >= 0.0 and not report:
            return None
        point = 0.5 * (result.getNearestPoint1() + result.getNearestPoint2())
        normal = -np.asarray(result.normal)  # coal's runs from the hand into the target
        if distance >= 0.0:
            return ContactForce(point, normal, -distance, np.zeros(3), np.full(3, np.nan)), None
        if not isinstance(hand_shape.shape, coal.Sphere):  # a sphere's patch is one point
            point = _patch_centre(placed, point)
        jacobian = self.scene.point_jacobian(q, point, hand_shape.joint)
        relative = jacobian @ v
        approach = float(normal @ relative)
        pushing = max(0.0, law.stiffness * -distance - law.damping * approach)
        sliding = relative - approach * normal
        speed = np.sqrt(sliding @ sliding + law.slip**2)
        force = pushing * normal - law.friction * pushing * sliding / speed
        return ContactForce(point, normal, -distance, force, relative), jacobian


class _Bounds:
    """Which hand shapes the target may touch: a broad phase before coal's distances.

    A shape is near when the target's centre lies within the target's bounding radius
    (coal's ``aabb_radius``) of the shape's own bounding box, in the shape's frame: a
    bound, so a shape left out is apart and its force zero. For hands of many shapes (the
    ``dualarm``'s two cups, ten boxes) it spares most of coal's distances, the plant's
    largest cost.
    """

    def __init__(self, shapes: Sequence[HandShape], target: coal.CollisionGeometry) -> None:
        target.computeLocalAABB()
        self.reach = target.aabb_radius
        self.joints = sorted({shape.joint for shape in shapes})
        self.carrier = np.array([self.joints.index(shape.joint) for shape in shapes])
        self.rotations = np.array([shape.placement.rotation for shape in shapes])
        self.origins = np.array([shape.placement.translation for shape in shapes])
        boxes = []
        for shape in shapes:
            shape.shape.computeLocalAABB()
            boxes.append((shape.shape.aabb_local.min_, shape.shape.aabb_local.max_))
        self.lower, self.upper = (np.array(side) for side in zip(*boxes, strict=True))

    def near(self, data: pin.Data, centre: np.ndarray) -> list[int]:
        """The indices of the shapes within reach of the target's centre ``centre`` [m]."""
        placed = [data.oMi[joint] for joint in self.joints]
        relative = np.array([joint.rotation.T @ (centre - joint.translation) for joint in placed])
        # the centre in each shape's frame, from its joint's
        local = np.einsum("kji,kj->ki", self.rotations, relative[self.carrier] - self.origins)
        gap = local - np.clip(local, self.lower, self.upper)
        return np.flatnonzero(np.einsum("ki,ki->k", gap, gap) <= self.reach**2).tolist()


def _patch_centre(placed: tuple, nearest: np.ndarray) -> np.ndarray:
    """Where the force of an overlapping pair acts: its contact patch's centre.

    Where two flat or straight surfaces meet (a face on a face, a bar on a face) the nearest
    points are not unique, and the ones coal returns move along the patch from one state to
    the next: a force there would jump, and the error-controlled steps with it. The patch
    (coal's contact patch, a polygon in the contact plane) has one centre: its area centroid,
    or the middle of a segment. A patch of one point (a sphere's) is the nearest points'
    midpoint, kept as it is.
    """
    collision = coal.CollisionResult()
    coal.collide(*placed, coal.CollisionRequest(), collision)
    if not collision.isCollision():  # touching at rounding level: the nearest points
        return nearest
    request = coal.ContactPatchRequest()
    patches = coal.ContactPatchResult(request)
    coal.computeContactPatch(*placed, collision, request, patches)
    patch = patches.getContactPatch(0)
    corners = np.array([patch.getPoint(i) for i in range(patch.size())])
    if len(corners) < 2:
        return nearest
    if len(corners) == 2:
        return corners.mean(axis=0)
    fan = [(corners[0], a, b) for a, b in itertools.pairwise(corners[1:])]
    areas = np.array([np.linalg.norm(np.cross(a - o, b - o)) for o, a, b in fan])
    if not areas.sum() > 0.0:  # the corners on one line
        return corners.mean(axis=0)
    centres = np.array([(o + a + b) / 3.0 for o, a, b in fan])
    return areas @ centres / areas.sum()


def _urdf_hand(robot: Robot, hand: str) -> tuple[HandShape, ...]:
    """The URDF's collision shapes on the link of the frame ``hand``.

    Raises:
        ModelError: There are none.
    """
    geometry = pin.buildGeomFromUrdfString(robot.model, robot.urdf_xml, pin.GeometryType.COLLISION)
    on_hand = tuple(
        HandShape(shape.geometry, shape.parentJoint, shape.placement)
        for shape in geometry.geometryObjects
        if robot.model.frames[shape.parentFrame].name == hand
    )
    if not on_hand:
        raise ModelError(
            f"robot {robot.name!r} has 0 collision shapes on its hand {hand!r}: "
            "give hand_radius, or a model whose hand link has a <collision> (the bundled "
            "'sixdof_hand')"
        )
    return on_hand
