"""Pose errors of the controlled frame and their saturations (§pose-errors).

All vectors and rotation matrices are expressed in the inertial frame I. A
rotation matrix ``A = [n s a]`` holds the frame's unit axes as columns
(eq. (10)(11)).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

_SQRT2 = math.sqrt(2.0)


class PoseError(NamedTuple):
    """Pose error of the controlled frame against a target (eq. (8)(13)(16))."""

    position: np.ndarray
    """e_L = p_T − p_E, shape (3,) [m] (eq. (8))."""
    axes: np.ndarray
    """E_A = [n_T − n_E; s_T − s_E; a_T − a_E], shape (9,) [-] (eq. (13))."""
    orientation: np.ndarray
    """e_A = ½ (n_E × n_T + s_E × s_T + a_E × a_T), shape (3,) [-] (eq. (16))."""


def skew(vector: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``x~`` with ``x~ a = x × a`` (§notation).

    Args:
        vector: Vector x, shape (3,).

    Returns:
        The skew-symmetric matrix, shape (3, 3).
    """
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axes_jacobian(rotation: np.ndarray) -> np.ndarray:
    """E_X = [n_E~; s_E~; a_E~], shape (9, 3), so that Ė_A = E_X ω_E (eq. (14)).

    Args:
        rotation: A_E = [n_E s_E a_E], shape (3, 3).
    """
    return np.vstack([skew(rotation[:, i]) for i in range(3)])


def pose_error(
    rotation: np.ndarray,
    position: np.ndarray,
    target_rotation: np.ndarray,
    target_position: np.ndarray,
) -> PoseError:
    """Position and orientation errors of a frame against a target (eq. (8)(13)(16)).

    Args:
        rotation: A_E of the controlled frame, shape (3, 3).
        position: p_E of the controlled frame, shape (3,) [m].
        target_rotation: A_T of the target, shape (3, 3).
        target_position: p_T of the target, shape (3,) [m].

    Returns:
        e_L, E_A and e_A. The identity e_A = −½ E_Xᵀ E_A (eq. (17)) holds.
    """
    rotation = np.asarray(rotation, dtype=float)
    target_rotation = np.asarray(target_rotation, dtype=float)
    # Column-major flattening stacks the columns: [n_T − n_E; s_T − s_E; a_T − a_E].
    axes = (target_rotation - rotation).ravel(order="F")
    # Σ_i a_i × b_i = vee(B Aᵀ − A Bᵀ) for the columns a_i of A_E and b_i of A_T, so
    # e_A = ½ vee(B Aᵀ − (B Aᵀ)ᵀ): Pinocchio's unSkew of B Aᵀ.
    orientation = pin.unSkew(target_rotation @ rotation.T)
    return PoseError(np.subtract(target_position, position), axes, orientation)


def squared_norm(vector: np.ndarray) -> float:
    """xᵀx of a vector, as a Python float."""
    return float(vector.dot(vector))


def saturate_position(
    position_error: np.ndarray, limit: float, squared: float | None = None
) -> np.ndarray:
    """Position-error saturation ē_L (eq. (34)).

    Args:
        position_error: e_L, shape (3,) [m].
        limit: e_Lmax > 0 [m]; ``inf`` disables the saturation.
        squared: e_Lᵀe_L when the caller has it already [m²].

    Returns:
        e_L if ‖e_L‖ ≤ e_Lmax, else e_L scaled to length e_Lmax.
    """
    length = math.sqrt(squared_norm(position_error) if squared is None else squared)
    return position_error if length <= limit else position_error * (limit / length)


def saturate_orientation(
    error: PoseError, limit: float, axes_squared: float | None = None
) -> np.ndarray:
    """Orientation-error saturation ē_A (eq. (35)).

    Args:
        error: The pose error (uses E_A and e_A).
        limit: e_Amax > 0 [-]; ``inf`` disables the saturation.
        axes_squared: E_AᵀE_A when the caller has it already [-].

    Returns:
        e_A if ‖E_A‖ ≤ √2 e_Amax, else √2 e_Amax e_A / ‖E_A‖.
    """
    length = math.sqrt(squared_norm(error.axes) if axes_squared is None else axes_squared)
    bound = _SQRT2 * limit
    return error.orientation if length <= bound else error.orientation * (bound / length)
