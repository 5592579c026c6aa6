"""The floating object of a cooperative system and the grasps that hold it (§cooperative).

The object is a rigid body whose frame origin is its CoM (:class:`ObjectBody`): a disc
(the paper's: its axis the object z axis, its Izz given), a uniform cylinder (the same
shape, its inertia from its mass) or a uniform box (edges along the object axes). A robot
holds a disc or a cylinder with its hand on the rim (:func:`rim_grasp` builds such a hand
pose) and a box on a face (:func:`face_grasp`); :func:`check_grasp` checks that a grasp
puts the hand on the object's surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import uniform_inertia
from gjmctl.exceptions import GraspError, ModelError
from gjmctl.pose import Pose

#: Default distance [m] a grasp point may lie off the object's rim.
GRASP_TOLERANCE = 1e-3


@dataclass(frozen=True)
class ObjectBody:
    """The floating object: a rigid disc (axis = object z), CoM at the object frame origin.

    Attributes:
        mass: Mass m_0 [kg].
        inertia: Rotational inertia I_0 about the CoM in object axes [kg·m²]:
            principal moments ``(Ixx, Iyy, Izz)`` or a 3×3 tensor.
        radius: Disc or cylinder radius [m]; grasp points must lie on its rim. A box's is
            half the diagonal of its x–y face (what a drawing or a view needs of its size).
        thickness: Disc thickness (cylinder length) along object z [m]; a box's z edge.
        color: RGBA colour for drawing.
        shape: ``"disc"`` or ``"cylinder"`` (round, grasped on the rim) or ``"box"``.
        size: A box's edges (a, b, c) along the object axes [m]; empty otherwise.
    """

    mass: float
    inertia: tuple[float, float, float] | np.ndarray
    radius: float
    thickness: float = 0.1
    color: tuple[float, float, float, float] = (0.95, 0.55, 0.15, 0.85)
    shape: str = "disc"
    size: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        tensor = self.inertia_tensor
        if not (np.isfinite(self.mass) and self.mass > 0.0):
            raise ModelError(f"object mass must be positive and finite, got {self.mass} kg")
        if not (np.allclose(tensor, tensor.T) and np.linalg.eigvalsh(tensor).min() > 0.0):
            raise ModelError(
                f"object inertia must be symmetric positive definite, got {tensor.tolist()} kg·m²"
            )
        if not (self.radius > 0.0 and self.thickness >= 0.0):
            raise ModelError(
                f"object radius must be positive and thickness non-negative, got "
                f"{self.radius} m, {self.thickness} m"
            )

    @classmethod
    def disc(cls, mass: float, izz: float, diameter: float, thickness: float = 0.1) -> ObjectBody:
        """A thin disc as the paper gives it: mass [kg], Izz [kg·m²], diameter [m].

        Ixx = Iyy = Izz / 2 (thin-disc ratio; they do not enter planar motion).
        """
        return cls(mass, (izz / 2.0, izz / 2.0, izz), diameter / 2.0, thickness)

    @classmethod
    def cylinder(cls, mass: float, diameter: float, length: float) -> ObjectBody:
        """A uniform cylinder (axis = object z): Izz = m r²/2, Ixx = Iyy = m (3r² + l²)/12."""
        moments = tuple(uniform_inertia("cylinder", (diameter / 2.0, length), mass))
        return cls(mass, moments, diameter / 2.0, length, shape="cylinder")

    @classmethod
    def box(cls, mass: float, size: tuple[float, float, float]) -> ObjectBody:
        """A uniform box of edges (a, b, c) along the object axes: I = m/12 (b²+c², a²+c², a²+b²).

        Raises:
            ModelError: Not three positive edges.
        """
        edges = np.asarray(size, dtype=float)
        if edges.shape != (3,) or not (np.isfinite(edges).all() and edges.min() > 0.0):
            raise ModelError(f"a box object needs three positive edges [m], got {size!r}")
        moments = tuple(uniform_inertia("box", tuple(edges), mass))
        half_diagonal = float(np.hypot(edges[0], edges[1])) / 2.0
        return cls(mass, moments, half_diagonal, float(edges[2]), shape="box",
                   size=tuple(edges.tolist()))  # fmt: skip

    @property
    def inertia_tensor(self) -> np.ndarray:
        """I_0 about the CoM in object axes, shape (3, 3) [kg·m²]."""
        values = np.asarray(self.inertia, dtype=float)
        return np.diag(values) if values.shape == (3,) else values.reshape(3, 3)

    @property
    def spatial_inertia(self) -> pin.Inertia:
        """Pinocchio inertia of the object in its own frame."""
        return pin.Inertia(float(self.mass), np.zeros(3), self.inertia_tensor)


#: The objects of the paper's robots-C experiments (§experiments).
OBJECT_531 = ObjectBody.disc(mass=100.0, izz=106.2, diameter=3.0)
OBJECT_532 = ObjectBody.disc(mass=1200.0, izz=2400.0, diameter=4.0)


def rim_grasp(angle: float, radius: float, z: float = 0.0) -> Pose:
    """Hand pose on the disc rim, hand x axis pointing at the disc centre.

    This reproduces ``planar3.urdf``: there the object centre is one radius
    beyond the hand tip along the hand x axis, which is ``rim_grasp(π, r)``
    (hand axes parallel to the object axes).

    Args:
        angle: Polar angle of the grasp point in the object x–y plane [rad].
        radius: Disc radius [m].
        z: Height of the grasp point along the object axis [m].
    """
    rotation = pin.rpy.rpyToMatrix(0.0, 0.0, float(angle) + np.pi)
    return Pose(rotation, np.array([radius * np.cos(angle), radius * np.sin(angle), z]))


#: A box's faces: the outward normal of each, in object axes.
FACES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0),
         "+z": (0, 0, 1), "-z": (0, 0, -1)}  # fmt: skip


def face_grasp(face: str, size: tuple[float, ...]) -> Pose:
    """Hand pose at the centre of a box's face, hand x axis along the inward normal.

    On the x and y faces this is :func:`rim_grasp` at the face's angle and half-edge (the
    hand's z axis along the object's, as a planar robot's); on the z faces the hand is
    turned about the object y axis.

    Args:
        face: One of :data:`FACES`.
        size: The box's edges (a, b, c) [m].

    Raises:
        GraspError: An unknown face (the valid ones listed).
    """
    if face not in FACES:
        raise GraspError(f"unknown box face {face!r}; valid: {', '.join(FACES)}")
    normal = np.asarray(FACES[face], dtype=float)
    axis = int(np.flatnonzero(normal)[0])
    point = normal * (np.asarray(size, dtype=float)[axis] / 2.0)
    if axis < 2:
        angle = float(np.arctan2(normal[1], normal[0]))
        return Pose(pin.rpy.rpyToMatrix(0.0, 0.0, angle + np.pi), point)
    return Pose(pin.rpy.rpyToMatrix(0.0, float(normal[2]) * np.pi / 2.0, 0.0), point)


def check_grasp(obj: ObjectBody, grasp: Pose, h: int, tolerance: float = GRASP_TOLERANCE) -> None:
    """Check that a grasp puts robot h's hand on the object's surface.

    The grasp point (the hand frame origin, in object coordinates) must lie
    within ``tolerance`` of the rim of a disc or cylinder (radial distance in
    the object x–y plane within ``radius ± tolerance``, height within
    ``thickness/2 + tolerance``), or of a box's surface (its signed distance).

    Args:
        obj: The object.
        grasp: Pose of robot h's hand in the object frame.
        h: Robot index (for the message).
        tolerance: Allowed distance of the grasp point from the rim [m].

    Raises:
        GraspError: The hand is off the object or inside it.
    """
    point = np.asarray(grasp.p, dtype=float)
    if obj.shape == "box":
        beyond = np.abs(point) - np.asarray(obj.size) / 2.0
        distance = float(np.linalg.norm(np.maximum(beyond, 0.0)) + min(beyond.max(), 0.0))
        if abs(distance) > tolerance:
            raise GraspError(
                f"grasp of robot {h} does not put the hand on the object: grasp point "
                f"{point.tolist()} m is {distance:.6g} m from the surface of the "
                f"{' x '.join(f'{e:g}' for e in obj.size)} m box (±{tolerance:g} m)"
            )
        return
    radial = float(np.hypot(point[0], point[1]))
    if abs(radial - obj.radius) > tolerance or abs(point[2]) > obj.thickness / 2 + tolerance:
        raise GraspError(
            f"grasp of robot {h} does not put the hand on the object: grasp point "
            f"{point.tolist()} m is {radial:.6g} m from the object axis and {point[2]:.6g} m "
            f"off its mid-plane; the rim is at radius {obj.radius:.6g} m (±{tolerance:g} m), "
            f"half-thickness {obj.thickness / 2:.6g} m"
        )
