"""Rigid placements in the inertial frame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from gjmctl.exceptions import StateError

_ORTHONORMAL_TOLERANCE = 1e-9  # |RᵀR − E| allowed, well above rounding of a stored matrix
_IDENTITY = np.eye(3)
_IDENTITY.setflags(write=False)


@dataclass(frozen=True)
class Pose:
    """A rigid placement: rotation R (columns = the frame's axes in I) and position p.

    Attributes:
        R: Rotation matrix, shape (3, 3), orthonormal with det +1.
        p: Position of the frame origin in I, shape (3,) [m].
    """

    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    p: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        rotation = _real(self.R, "Pose.R")
        position = _real(self.p, "Pose.p")
        if rotation.shape != (3, 3):
            raise StateError(f"Pose.R must have shape (3, 3), got {rotation.shape}")
        if position.shape != (3,) or not np.isfinite(position).all():
            raise StateError(f"Pose.p must have shape (3,), finite [m], got {self.p!r:.80}")
        if not (
            np.abs(rotation.T @ rotation - _IDENTITY).max() <= _ORTHONORMAL_TOLERANCE  # NaN fails
            and np.linalg.det(rotation) > 0.0
        ):
            raise StateError("Pose.R is not a rotation matrix (orthonormal, det +1)")
        object.__setattr__(self, "R", rotation)
        object.__setattr__(self, "p", position)

    @classmethod
    def from_rpy(cls, rpy: tuple[float, float, float], p: tuple[float, float, float]) -> Pose:
        """Pose from roll-pitch-yaw angles [rad] (URDF convention) and a position [m].

        Raises:
            StateError: ``rpy`` is not three finite numbers, or ``p`` not a position.
        """
        angles = _real(rpy, "Pose.from_rpy rpy")
        if angles.shape != (3,) or not np.isfinite(angles).all():
            raise StateError(f"Pose.from_rpy: rpy must be 3 finite angles in rad, got {rpy!r:.80}")
        return cls(pin.rpy.rpyToMatrix(*angles.tolist()), p)

    def to_se3(self) -> pin.SE3:
        """The same placement as a Pinocchio ``SE3``."""
        return pin.SE3(self.R, self.p)


def _real(value: object, name: str) -> np.ndarray:
    """``value`` as a float array (a copy), if it holds real numbers only."""
    try:
        array = np.array(value)
    except (ValueError, TypeError):  # ragged
        array = np.array(None)
    if array.dtype.kind not in "iuf":
        raise StateError(f"{name} must hold real numbers, got {value!r:.80}")
    return array.astype(float)
