"""The floating object of a cooperative system and the grasps that hold it (§cooperative).

The object is a rigid disc whose axis is the object z axis and whose frame
origin is its CoM (:class:`ObjectBody`); a robot holds it with its hand on the
disc's rim (:func:`rim_grasp` builds such a hand pose, :func:`check_grasp`
checks one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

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
        radius: Disc radius [m]; grasp points must lie on its rim.
        thickness: Disc thickness along object z [m] (drawing and grasp check).
        color: RGBA colour for drawing.
    """

    mass: float
    inertia: tuple[float, float, float] | np.ndarray
    radius: float
    thickness: float = 0.1
    color: tuple[float, float, float, float] = (0.95, 0.55, 0.15, 0.85)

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


def check_grasp(obj: ObjectBody, grasp: Pose, h: int, tolerance: float = GRASP_TOLERANCE) -> None:
    """Check that a grasp puts robot h's hand on the disc's rim.

    The grasp point (the hand frame origin, in object coordinates) must lie
    within ``tolerance`` of the rim: radial distance in the object x–y plane
    within ``radius ± tolerance`` and height within ``thickness/2 + tolerance``.

    Args:
        obj: The object.
        grasp: Pose of robot h's hand in the object frame.
        h: Robot index (for the message).
        tolerance: Allowed distance of the grasp point from the rim [m].

    Raises:
        GraspError: The hand is off the object or inside it.
    """
    point = np.asarray(grasp.p, dtype=float)
    radial = float(np.hypot(point[0], point[1]))
    if abs(radial - obj.radius) > tolerance or abs(point[2]) > obj.thickness / 2 + tolerance:
        raise GraspError(
            f"grasp of robot {h} does not put the hand on the object: grasp point "
            f"{point.tolist()} m is {radial:.6g} m from the object axis and {point[2]:.6g} m "
            f"off its mid-plane; the rim is at radius {obj.radius:.6g} m (±{tolerance:g} m), "
            f"half-thickness {obj.thickness / 2:.6g} m"
        )
