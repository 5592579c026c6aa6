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


#: Where coal's GJK and EPA stop [m] for a pair of boxes: polytopes, on which both searches
#: end on the shapes' features, so their distances and depths come to rounding (not to
#: coal's default 1e-6 m, whose error would be k × 1e-6 of force).
EXACT_TOLERANCE = 1e-12
#: The same for a pair with a curved shape (a cylinder): coal's default. There the searches
#: only converge towards the surface, and at EXACT_TOLERANCE EPA runs out of iterations and
#: returns no distance at all.
CURVED_TOLERANCE = 1e-6


def geometry_tolerance(hand: coal.CollisionGeometry, target: coal.CollisionGeometry) -> float:
    """Where coal's GJK and EPA stop for the pair (hand shape, target) [m]."""
    boxes = isinstance(hand, coal.Box) and isinstance(target, coal.Box)
    return EXACT_TOLERANCE if boxes else CURVED_TOLERANCE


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

    Attributes:
        hand_shapes: The hand's shapes; target_shape: the target's.
        geometry: Both as a Pinocchio geometry, pair i = (hand shape i, target).
        tolerances: Where coal's GJK and EPA stop on each pair [m]
            (:func:`geometry_tolerance`).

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
        self.geometry = _pairs(scene, self.hand_shapes, self.target_shape)
        self._geometry_data = pin.GeometryData(self.geometry)
        self.tolerances = [
            geometry_tolerance(shape.shape, self.target_shape) for shape in self.hand_shapes
        ]
        requests = zip(
            self._geometry_data.distanceRequests,
            self._geometry_data.collisionRequests,
            self.tolerances,
            strict=True,
        )
        for distance, collision, tolerance in requests:
            distance.gjk_tolerance = distance.epa_tolerance = tolerance
            collision.gjk_tolerance = collision.epa_tolerance = tolerance
            collision.enable_contact = True  # coal's own defaults, for the patches
            collision.distance_upper_bound = np.inf

    def at(self, q: np.ndarray, v: np.ndarray) -> ContactForce:
        """The contact at the state (q, v) (module doc): of the hand shape nearest the target."""
        _, total, nearest = self._sum(q, v, report=True)
        return nearest._replace(force=total)

    def joint_force(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Σ Jᵢᵀ Fᵢ, the generalized force of the contact, shape (nv,), and F on the hand [N]."""
        pushed, total, _ = self._sum(q, v, report=False)
        return pushed, total

    def _sum(
        self, q: np.ndarray, v: np.ndarray, report: bool
    ) -> tuple[np.ndarray, np.ndarray, ContactForce | None]:
        """Σ Jᵢᵀ Fᵢ over the hand's shapes, their total force, and (``report``) the nearest's.

        One pass of Pinocchio's geometry places every shape at q and gives each pair's signed
        distance (coal's GJK and EPA, in C++) and the pair of the least (the deepest overlap,
        or the nearest to touching): the shapes apart push with no force, and only those that
        overlap need their patch and their Jacobian.
        """
        model, data, geometry = self.scene.model, self.scene.data, self._geometry_data
        nearest_pair = pin.computeDistances(model, data, self.geometry, geometry, q)
        results = geometry.distanceResults
        pushed, total, nearest = np.zeros(model.nv), np.zeros(3), None
        overlapping = (
            [pair for pair, result in enumerate(results) if result.min_distance < 0.0]
            if results[nearest_pair].min_distance < 0.0
            else []
        )
        if overlapping:
            pin.computeJointJacobians(model, data, q)
        for pair in overlapping:
            contact, jacobian = self._touch(pair, v)
            if contact.force.any():
                pushed += jacobian.T @ contact.force
                total += contact.force
            if pair == nearest_pair:
                nearest = contact
        if report and nearest is None:  # apart: the pair nearest to touching
            nearest, _ = self._touch(nearest_pair, v)
        return pushed, total, nearest

    def _touch(self, pair: int, v: np.ndarray) -> tuple[ContactForce, np.ndarray | None]:
        """One hand shape's contact and, while it overlaps, J at its point (None while apart).

        The geometry's distances and (while any overlap) the joint Jacobians are those of q.
        """
        law, geometry = self.law, self._geometry_data
        result = geometry.distanceResults[pair]
        distance = result.min_distance
        point = 0.5 * (result.getNearestPoint1() + result.getNearestPoint2())
        normal = -np.asarray(result.normal)  # coal's runs from the hand into the target
        if distance >= 0.0:
            return ContactForce(point, normal, -distance, np.zeros(3), np.full(3, np.nan)), None
        hand_shape = self.hand_shapes[pair]
        if not isinstance(hand_shape.shape, coal.Sphere):  # a sphere's patch is one point
            point = _patch_centre(self.geometry, geometry, pair, point)
        jacobian = self.scene.relative_jacobian(point, hand_shape.joint)
        relative = jacobian @ v
        approach = float(normal @ relative)
        pushing = max(0.0, law.stiffness * -distance - law.damping * approach)
        sliding = relative - approach * normal
        speed = np.sqrt(sliding @ sliding + law.slip**2)
        force = pushing * normal - law.friction * pushing * sliding / speed
        return ContactForce(point, normal, -distance, force, relative), jacobian


def _pairs(
    scene: CaptureScene, hand: Sequence[HandShape], target: coal.CollisionGeometry
) -> pin.GeometryModel:
    """The hand's shapes and the target's as a Pinocchio geometry, pair i = (hand i, target)."""
    geometry = pin.GeometryModel()
    for index, shape in enumerate(hand):
        geometry.addGeometryObject(
            pin.GeometryObject(f"hand_{index}", shape.joint, shape.placement, shape.shape)
        )
    carrier = scene.model.frames[scene.target_frame].parentJoint
    last = geometry.addGeometryObject(
        pin.GeometryObject("target", carrier, pin.SE3.Identity(), target)
    )
    for index in range(len(hand)):
        geometry.addCollisionPair(pin.CollisionPair(index, last))
    return geometry


def _patch_centre(
    model: pin.GeometryModel, data: pin.GeometryData, pair: int, nearest: np.ndarray
) -> np.ndarray:
    """Where the force of an overlapping pair acts: its contact patch's centre.

    Where two flat or straight surfaces meet (a face on a face, a bar on a face) the nearest
    points are not unique, and the ones coal returns move along the patch from one state to
    the next: a force there would jump, and the error-controlled steps with it. The patch
    (coal's contact patch, a polygon in the contact plane) has one centre: its area centroid,
    or the middle of a segment. A patch of one point (a sphere's) is the nearest points'
    midpoint, kept as it is. ``data`` holds the pair's placements.
    """
    if not pin.computeCollision(model, data, pair):  # touching at rounding level
        return nearest
    pin.computeContactPatch(model, data, pair)
    patch = data.contactPatchResults[pair].getContactPatch(0)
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
