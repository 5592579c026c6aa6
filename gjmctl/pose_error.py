"""Pose errors of the controlled frame and their saturations (method.md §3).

All vectors and rotation matrices are expressed in the inertial frame I. A
rotation matrix ``A = [n s a]`` holds the frame's unit axes as columns
(method.md eq. (10)(11)).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class PoseError(NamedTuple):
    """Pose error of the controlled frame against a target (method.md eq. (8)(13)(16))."""

    position: np.ndarray
    """e_L = p_T − p_E, shape (3,) [m] (eq. (8))."""
    axes: np.ndarray
    """E_A = [n_T − n_E; s_T − s_E; a_T − a_E], shape (9,) [-] (eq. (13))."""
    orientation: np.ndarray
    """e_A = ½ (n_E × n_T + s_E × s_T + a_E × a_T), shape (3,) [-] (eq. (16))."""


def skew(vector: np.ndarray) -> np.ndarray:
    """Cross-product matrix ``x~`` with ``x~ a = x × a`` (method.md §1).

    Args:
        vector: Vector x, shape (3,).

    Returns:
        The skew-symmetric matrix, shape (3, 3).
    """
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axes_jacobian(rotation: np.ndarray) -> np.ndarray:
    """E_X = [n_E~; s_E~; a_E~], shape (9, 3), so that Ė_A = E_X ω_E (method.md eq. (14)).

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
    axes = (np.asarray(target_rotation) - np.asarray(rotation)).T.reshape(9)
    # Σ_i a_i × b_i = vee(B Aᵀ − A Bᵀ) for the columns a_i of A_E and b_i of A_T.
    product = target_rotation @ rotation.T
    orientation = 0.5 * np.array(
        [
            product[2, 1] - product[1, 2],
            product[0, 2] - product[2, 0],
            product[1, 0] - product[0, 1],
        ]
    )
    return PoseError(np.asarray(target_position) - np.asarray(position), axes, orientation)


def saturate_position(position_error: np.ndarray, limit: float) -> np.ndarray:
    """Position-error saturation ē_L (method.md eq. (34)).

    Args:
        position_error: e_L, shape (3,) [m].
        limit: e_Lmax > 0 [m]; ``inf`` disables the saturation.

    Returns:
        e_L if ‖e_L‖ ≤ e_Lmax, else e_L scaled to length e_Lmax.
    """
    norm = math.sqrt(float(position_error @ position_error))
    return position_error if norm <= limit else position_error * (limit / norm)


def saturate_orientation(error: PoseError, limit: float) -> np.ndarray:
    """Orientation-error saturation ē_A (method.md eq. (35)).

    Args:
        error: The pose error (uses E_A and e_A).
        limit: e_Amax > 0 [-]; ``inf`` disables the saturation.

    Returns:
        e_A if ‖E_A‖ ≤ √2 e_Amax, else √2 e_Amax e_A / ‖E_A‖.
    """
    norm = math.sqrt(float(error.axes @ error.axes))
    bound = np.sqrt(2.0) * limit
    return error.orientation if norm <= bound else error.orientation * (bound / norm)
