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
        rotation = np.array(self.R, dtype=float)
        position = np.array(self.p, dtype=float)
        if rotation.shape != (3, 3):
            raise StateError(f"Pose.R must have shape (3, 3), got {rotation.shape}")
        if position.shape != (3,):
            raise StateError(f"Pose.p must have shape (3,), got {position.shape}")
        if not (
            np.abs(rotation.T @ rotation - _IDENTITY).max() <= _ORTHONORMAL_TOLERANCE  # NaN fails
            and np.linalg.det(rotation) > 0.0
        ):
            raise StateError("Pose.R is not a rotation matrix (orthonormal, det +1)")
        object.__setattr__(self, "R", rotation)
        object.__setattr__(self, "p", position)

    @classmethod
    def from_rpy(cls, rpy: tuple[float, float, float], p: tuple[float, float, float]) -> Pose:
        """Pose from roll-pitch-yaw angles [rad] (URDF convention) and a position [m]."""
        return cls(pin.rpy.rpyToMatrix(*map(float, rpy)), np.asarray(p, dtype=float))

    def to_se3(self) -> pin.SE3:
        """The same placement as a Pinocchio ``SE3``."""
        return pin.SE3(self.R, self.p)
