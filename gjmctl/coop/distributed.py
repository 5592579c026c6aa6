"""Centralized and distributed GJMs of a cooperative system (eqs. (41)–(46)).

Coordinates of the paper: the object velocity is ξ_0 = [v_0; ω_0] (CoM
velocity and angular velocity, world axes); momentum is [P; L] with L about
the inertial origin, world axes. Pinocchio's tree works in the object's LOCAL
frame at its CoM, twist ``ν = B ξ_0`` with ``B = diag(Rᵀ, Rᵀ)`` and momentum
``h_loc``; the two are related by ``[P; L] = T h_loc``,
``T = [[R, 0], [r_0~ R, R]]`` (R, r_0: object attitude and CoM). So a block
``K`` of Pinocchio's mass matrix (momentum per local twist) is ``T K B`` in
the paper's coordinates, and ``T K`` for a block per joint rate.

* (43): ``H_hs = T M^h_rr B`` and ``H_hm = T M^h_rj``, with ``M^h`` the mass
  matrix of robot h's branch alone on a massless object root
  (:attr:`CooperativeSystem.branch_models`) — robot h's parameters only;
  ``H_0s = [[m_0 E, 0], [m_0 r_0~, R I_0 Rᵀ]]`` is the object's.
* (42): ``J_c = −J_cs H_cs⁻¹ H_cm`` with ``H_cs = H_0s + Σ_h H_hs``,
  ``J_cs = [[E, −(p_int − r_0)~], [0, E]]``.
* (45)(46): with shares ``A_h`` (constant, diagonal, Σ A_h = E),
  ``H̃_hs = H_hs + A_h H_0s`` and ``Jʰ = −J_cs H̃_hs⁻¹ H_hm``.

A_h acts on the rows of H_0s, i.e. on the paper's momentum coordinates [P; L]
(world axes, L about the inertial origin). For a scalar share a E (the
paper's case) this is the same as giving robot h an object of mass a m_0 and
inertia a I_0, whatever the coordinates.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.exceptions import ShareError

#: Tolerance on Σ A_h = E and on the off-diagonal entries of A_h.
SHARE_TOLERANCE = 1e-9


class MomentumCoefficients(NamedTuple):
    """Robot h's momentum coefficients (eq. (43)), paper coordinates."""

    H_hs: np.ndarray
    """Momentum [P; L] per unit object twist ξ_0, shape (6, 6)."""
    H_hm: np.ndarray
    """Momentum [P; L] per unit joint rate θ̇ʰ (robot order), shape (6, n_h)."""


class DistributedGjm(NamedTuple):
    """Robot h's distributed GJM (eq. (46)) and its singularity measures."""

    index: int
    """Robot index h."""
    gjm: np.ndarray
    """Jʰ on the task rows, shape (rows, n_h): ξ_int = Jʰ θ̇ʰ."""
    full: np.ndarray
    """Jʰ with all six rows, shape (6, n_h)."""
    H_tilde: np.ndarray
    """H̃_hs = H_hs + A_h H_0s, shape (6, 6) (eq. (45))."""
    H_hm: np.ndarray
    """H_hm, shape (6, n_h) (eq. (43))."""
    determinant: float
    """det Jʰ when square, else NaN."""
    smallest_singular_value: float
    """σ_min(Jʰ) on the task rows."""


def _cross(vector: np.ndarray) -> np.ndarray:
    return pin.skew(np.asarray(vector, dtype=float))


def _blocks(
    top_left: np.ndarray, top_right: np.ndarray, bottom_left: np.ndarray, bottom_right: np.ndarray
) -> np.ndarray:
    """The 6×6 matrix [[top_left, top_right], [bottom_left, bottom_right]] of 3×3 blocks.

    Kept speed trick: ``np.block`` would cost 25 % of a Python ``coop_tracking`` period.
    """
    matrix = np.empty((6, 6))
    matrix[:3, :3], matrix[:3, 3:] = top_left, top_right
    matrix[3:, :3], matrix[3:, 3:] = bottom_left, bottom_right
    return matrix


_ZERO_3 = np.zeros((3, 3))
_IDENTITY_3 = np.eye(3)


def _transforms(pose: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """T (local momentum → paper momentum) and B (paper twist → local twist)."""
    rotation, position = pose.rotation, pose.translation
    t = _blocks(rotation, _ZERO_3, _cross(position) @ rotation, rotation)
    b = _blocks(rotation.T, _ZERO_3, _ZERO_3, rotation.T)
    return t, b


def object_momentum_coefficient(system: CooperativeSystem, object_pose: pin.SE3) -> np.ndarray:
    """H_0s = [[m_0 E, 0], [m_0 r_0~, R I_0 Rᵀ]] (eq. (43)), shape (6, 6)."""
    rotation, position = object_pose.rotation, object_pose.translation
    mass = system.obj.mass
    return _blocks(
        mass * _IDENTITY_3,
        _ZERO_3,
        mass * _cross(position),
        rotation @ system.obj.inertia_tensor @ rotation.T,
    )


def poi_matrix(system: CooperativeSystem, object_pose: pin.SE3) -> np.ndarray:
    """J_cs = [[E, −(p_int − r_0)~], [0, E]] (eq. (42)): ξ_int = J_cs ξ_0, shape (6, 6)."""
    offset = object_pose.rotation @ system.poi.p
    return _blocks(_IDENTITY_3, -_cross(offset), _ZERO_3, _IDENTITY_3)


def momentum_coefficients(
    system: CooperativeSystem, h: int, object_pose: pin.SE3, theta: np.ndarray
) -> MomentumCoefficients:
    """H_hs and H_hm of robot h (eq. (43)) from robot h's branch alone.

    Args:
        system: The cooperative system.
        h: Robot index.
        object_pose: Object placement in I (object frame origin = CoM).
        theta: Robot h's joint angles, its own order [rad].
    """
    q = system.branch_configuration(h, object_pose, theta)  # checks h and theta
    model, data = system.branch_models[h], system.branch_datas[h]
    mass = pin.crba(model, data, q)
    t, b = _transforms(object_pose)
    # Branch model's rates are θ̇ʰ reversed (θ̇ʰ_n first): reverse the columns back.
    return MomentumCoefficients(t @ mass[:6, :6] @ b, t @ mass[:6, 6:][:, ::-1])


def equal_shares(count: int) -> list[np.ndarray]:
    """A_h = E / M for every robot (the default)."""
    return [np.eye(6) / count for _ in range(count)]


def check_shares(system: CooperativeSystem, shares: Sequence[object] | None) -> list[np.ndarray]:
    """Validate shares A_h and return them as 6×6 diagonal matrices.

    Each share may be a scalar a (A_h = a E), six diagonal entries or a 6×6
    diagonal matrix. ``None`` gives :func:`equal_shares`.

    Raises:
        ShareError: Wrong number of shares, a share that is not diagonal or
            not finite, or shares that do not sum to E.
    """
    if shares is None:
        return equal_shares(system.count)
    shares = list(shares)
    if len(shares) != system.count:
        raise ShareError(f"need one share A_h per robot ({system.count}), got {len(shares)}")
    matrices = [_share_matrix(share, h) for h, share in enumerate(shares)]
    total = np.diag(sum(matrices))
    if np.abs(total - 1.0).max() > SHARE_TOLERANCE:
        raise ShareError(
            f"shares must sum to E (eq. (44)): the diagonal of Σ A_h is {total.tolist()}"
        )
    return matrices


def _share_matrix(share: object, h: int) -> np.ndarray:
    """A_h as a 6×6 diagonal matrix from a scalar, 6 entries or a 6×6 matrix."""
    values = np.asarray(share, dtype=float)
    if values.ndim == 0:
        matrix = float(values) * np.eye(6)
    elif values.shape == (6,):
        matrix = np.diag(values)
    elif values.shape == (6, 6):
        matrix = values.copy()
    else:
        raise ShareError(
            f"share A_{h} must be a scalar, 6 diagonal entries or a 6×6 diagonal matrix, "
            f"got shape {values.shape}"
        )
    if not np.all(np.isfinite(matrix)):
        raise ShareError(f"share A_{h} has non-finite entries")
    if np.abs(matrix - np.diag(np.diag(matrix))).max() > SHARE_TOLERANCE:
        raise ShareError(f"share A_{h} must be diagonal (eq. (44)), got {matrix.tolist()}")
    return matrix


def _measures(gjm: np.ndarray) -> tuple[float, float]:
    square = gjm.shape[0] == gjm.shape[1]
    sigma = np.linalg.svd(gjm, compute_uv=False)
    return (float(np.linalg.det(gjm)) if square else float("nan"), float(sigma[-1]))


def distributed_gjm(
    system: CooperativeSystem,
    h: int,
    object_pose: pin.SE3,
    theta: np.ndarray,
    share: object = None,
) -> DistributedGjm:
    """Robot h's distributed GJM Jʰ = −J_cs H̃_hs⁻¹ H_hm (eqs. (45)(46)).

    Uses robot h's own links and its share of the object only: the cost does
    not depend on the number of robots M.

    Args:
        system: The cooperative system.
        h: Robot index.
        object_pose: Object placement in I (measured, A4).
        theta: Robot h's joint angles [rad].
        share: A_h (scalar, 6 diagonal entries or 6×6); default 1/M. Not
            checked against the others' shares: use :func:`distributed_gjms`
            or :func:`check_shares` for that.
    """
    branch = system.branch(h)
    share_matrix = np.eye(6) / system.count if share is None else _share_matrix(share, h)
    coefficients = momentum_coefficients(system, branch.index, object_pose, theta)
    h_tilde = coefficients.H_hs + share_matrix @ object_momentum_coefficient(system, object_pose)
    full = -poi_matrix(system, object_pose) @ np.linalg.solve(h_tilde, coefficients.H_hm)
    gjm = full[list(system.rows), :]
    determinant, sigma = _measures(gjm)
    return DistributedGjm(branch.index, gjm, full, h_tilde, coefficients.H_hm, determinant, sigma)


def distributed_gjms(
    state: CoopState, shares: Sequence[object] | None = None
) -> list[DistributedGjm]:
    """Every robot's distributed GJM at a cooperative state (eq. (46)).

    Raises:
        ShareError: See :func:`check_shares`.
    """
    system = state.system
    matrices = check_shares(system, shares)
    pose = state.object_pose
    return [
        distributed_gjm(system, h, pose, theta, matrices[h]) for h, theta in enumerate(state.thetas)
    ]


def centralized_gjm_from_parts(state: CoopState) -> np.ndarray:
    """J_c = −J_cs H_cs⁻¹ H_cm assembled from the per-body parts (eqs. (42)(43)).

    An independent route to :attr:`CoopState.centralized_gjm`; columns in
    θ̇_c order, task rows.
    """
    system = state.system
    pose = state.object_pose
    h_cs = object_momentum_coefficient(system, pose)
    columns = []
    for h, theta in enumerate(state.thetas):
        coefficients = momentum_coefficients(system, h, pose, theta)
        h_cs = h_cs + coefficients.H_hs
        columns.append(coefficients.H_hm)
    full = -poi_matrix(system, pose) @ np.linalg.solve(h_cs, np.hstack(columns))
    return full[list(system.rows), :]
