"""Joint-space damping for the transpose laws (§joint-damping).

For a redundant arm (n > 6) the task damping J*ᵀK_dJ* has a null space: the
self-motion θ̇ ∈ ker J* is not damped at all. An optional diagonal
D = diag(d_i) ≥ 0 [N·m·s/rad] adds

    τ = J*ᵀ(K_e ē − K_d ξ) − D θ̇

and enters the sampled damping margin as

    μ = T λ_max(H*⁻¹(J*ᵀK_dJ* + D)),

which is the margin of the stacked rows [J*; E] with the block gain
blockdiag(K_d, D): ``[J*; E]ᵀ blockdiag(K_d, D) [J*; E] = J*ᵀK_dJ* + D``, so
the one kernel :func:`~gjmctl.control.task.sampled_damping_margin` serves both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gjmctl.control.task import sampled_damping_margin
from gjmctl.exceptions import GainError


def joint_damping_matrix(value: float | Sequence[float] | np.ndarray, joints: int) -> np.ndarray:
    """D = diag(d_i) from one number (every joint) or one number per joint [N·m·s/rad].

    Args:
        value: d ≥ 0 for every joint, or a list of ``joints`` numbers d_i ≥ 0.
        joints: The robot's joint count n.

    Returns:
        D, shape (n, n); all zeros when the damping is off.

    Raises:
        GainError: Not a number or a list of n numbers, not finite or negative.
    """
    expected = f"a number >= 0 or a list of {joints} numbers >= 0 (one per joint) [N·m·s/rad]"
    if isinstance(value, bool):
        raise GainError(f"joint_damping must be {expected}, got {value!r}")
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GainError(f"joint_damping must be {expected}, got {value!r}") from exc
    if array.ndim == 0:
        array = np.full(joints, float(array))
    elif array.shape != (joints,):
        raise GainError(f"joint_damping must be {expected}; got shape {array.shape}")
    if not (np.all(np.isfinite(array)) and np.all(array >= 0.0)):
        raise GainError(f"joint_damping must be {expected}, got {array.tolist()}")
    return np.diag(array)


def joint_damped_margin(
    reduced_inertia: np.ndarray,
    gjm: np.ndarray,
    damping: np.ndarray,
    joint_damping: np.ndarray | None,
    period: float,
) -> float:
    """μ = T λ_max(H*⁻¹(J*ᵀK_dJ* + D)) (§joint-damping) [-].

    Args:
        reduced_inertia: H*, shape (n, n) [kg·m²].
        gjm: J* (or a robot's distributed Jʰ), shape (rows, n).
        damping: K_d in task-row order, shape (rows, rows).
        joint_damping: D, shape (n, n); ``None`` when off (then exactly the
            task-damping margin of §damping-margin, no extra work).
        period: Sampling period T > 0 [s].
    """
    if joint_damping is None:
        return sampled_damping_margin(reduced_inertia, gjm, damping, period)
    rows, joints = gjm.shape
    stacked = np.vstack((gjm, np.eye(joints)))  # [J*; E]
    gains = np.zeros((rows + joints, rows + joints))
    gains[:rows, :rows] = damping
    gains[rows:, rows:] = joint_damping  # blockdiag(K_d, D)
    return sampled_damping_margin(reduced_inertia, stacked, gains, period)
