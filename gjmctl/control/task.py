"""The task space of a law: linear and angular rows, and the (saturated) task errors.

A GJM has one row per task row of the controlled-frame twist
``[v_x, v_y, v_z, ω_x, ω_y, ω_z]`` (``Robot.rows``). Rows below 3 are linear,
rows 3 and above angular, so the planar task ``(0, 1, 5)`` has linear axes
(x, y) and angular axis (z): ``J_L*`` is the GJM's first two rows, ``J_A*`` its
last, and the laws use the x, y components of e_L and the z component of e_A.
"""

from __future__ import annotations

import math
from functools import cache
from typing import NamedTuple

import numpy as np

from gjmctl.control.base import Target
from gjmctl.dynamics import State
from gjmctl.exceptions import ControllerError, GainError
from gjmctl.native import compiled
from gjmctl.pose_error import (
    PoseError,
    pose_error,
    saturate_orientation,
    saturate_position,
    squared_norm,
)


class TaskSplit(NamedTuple):
    """Which task rows are linear and which angular (eq. (5)(6))."""

    linear_rows: tuple[int, ...]
    """Positions, among the GJM's rows, of the linear rows (J_L* = J*[linear_rows])."""
    angular_rows: tuple[int, ...]
    """Positions, among the GJM's rows, of the angular rows (J_A* = J*[angular_rows])."""
    linear_axes: tuple[int, ...]
    """Components of e_L and v_E (x=0, y=1, z=2) that the linear rows control."""
    angular_axes: tuple[int, ...]
    """Components of e_A and ω_E (x=0, y=1, z=2) that the angular rows control."""

    @property
    def size(self) -> int:
        """Task dimension (number of GJM rows)."""
        return len(self.linear_rows) + len(self.angular_rows)

    @property
    def linear(self) -> slice | np.ndarray:
        """Index of the linear rows (a slice when contiguous, as for both task kinds)."""
        return as_index(self.linear_rows)

    @property
    def angular(self) -> slice | np.ndarray:
        """Index of the angular rows."""
        return as_index(self.angular_rows)

    def stack(self, linear: np.ndarray, angular: np.ndarray) -> np.ndarray:
        """Place a linear and an angular part in task-row order, shape (size,)."""
        if linear_first(self.linear_rows, self.angular_rows):  # both task kinds
            return np.concatenate((linear, angular))
        vector = np.empty(self.size)
        vector[self.linear] = linear
        vector[self.angular] = angular
        return vector

    def block_diag(self, linear: np.ndarray, angular: np.ndarray) -> np.ndarray:
        """diag(K_L, K_A) in task-row order, shape (size, size)."""
        matrix = np.zeros((self.size, self.size))
        rows, columns = self.linear, self.angular
        if isinstance(rows, slice) and isinstance(columns, slice):  # both task kinds
            matrix[rows, rows] = linear
            matrix[columns, columns] = angular
        else:
            matrix[np.ix_(self.linear_rows, self.linear_rows)] = linear
            matrix[np.ix_(self.angular_rows, self.angular_rows)] = angular
        return matrix


def as_index(positions: tuple[int, ...]) -> slice | np.ndarray:
    """A NumPy index for ``positions``: a slice when they are contiguous, else an index array."""
    if positions and positions == tuple(range(positions[0], positions[-1] + 1)):
        return slice(positions[0], positions[-1] + 1)
    return np.array(positions, dtype=int)


@cache
def linear_first(linear_rows: tuple[int, ...], angular_rows: tuple[int, ...]) -> bool:
    """Whether the task rows are the linear ones, then the angular ones (as for both task kinds)."""
    return linear_rows + angular_rows == tuple(range(len(linear_rows) + len(angular_rows)))


def split_task(rows: tuple[int, ...]) -> TaskSplit:
    """Split task rows (``Robot.rows``) into their linear and angular parts.

    Args:
        rows: Rows of a LOCAL_WORLD_ALIGNED twist kept by the task, e.g.
            ``(0, 1, 2, 3, 4, 5)`` or ``(0, 1, 5)``.
    """
    linear = tuple(i for i, row in enumerate(rows) if row < 3)
    angular = tuple(i for i, row in enumerate(rows) if row >= 3)
    return TaskSplit(
        linear_rows=linear,
        angular_rows=angular,
        linear_axes=tuple(rows[i] for i in linear),
        angular_axes=tuple(rows[i] - 3 for i in angular),
    )


class TaskError(NamedTuple):
    """Pose error of the controlled frame, full and restricted to the task (eq. (34)(35))."""

    error: PoseError
    """Unsaturated e_L, E_A, e_A (all components)."""
    linear: np.ndarray
    """ē_L on the task's linear axes, shape (len(linear_axes),) [m] (eq. (34))."""
    angular: np.ndarray
    """ē_A on the task's angular axes, shape (len(angular_axes),) [-] (eq. (35))."""
    position_squared: float
    """e_Lᵀe_L on the task's linear axes, unsaturated (‖e_L‖ is what (34) limits) [m²]."""
    axes_squared: float
    """E_AᵀE_A, all nine components (‖E_A‖ is what (35) compares with √2 e_Amax) [-]."""
    task: np.ndarray
    """ē = [ē_L; ē_A] in task-row order, shape (rows,) [m, -]: the error law (18) acts on."""


def task_error(
    state: State,
    target: Target,
    split: TaskSplit,
    position_limit: float = np.inf,
    orientation_limit: float = np.inf,
) -> TaskError:
    """The pose error against ``target`` and its saturated task components.

    The position saturation (34) acts on the task's components of e_L (all
    three for a spatial task, x and y for a planar one); the orientation
    saturation (35) compares the full ‖E_A‖ with √2 e_Amax and scales e_A,
    whose task components are then kept.

    Args:
        state: The measured state (uses the controlled-frame pose).
        target: The desired pose.
        split: The task's linear and angular rows.
        position_limit: e_Lmax [m]; ``inf`` disables (34).
        orientation_limit: e_Amax [-]; ``inf`` disables (35).
    """
    pose = state.frame_pose
    return pose_task_error(
        pose.rotation, pose.position, target, split, position_limit, orientation_limit
    )


def pose_task_error(
    rotation: np.ndarray,
    position: np.ndarray,
    target: Target,
    split: TaskSplit,
    position_limit: float = np.inf,
    orientation_limit: float = np.inf,
) -> TaskError:
    """:func:`task_error` for a controlled-frame pose given directly (no :class:`State`).

    Used where the controlled frame is not a single robot's frame, e.g. the
    point of interest on a cooperatively held object (§distributed-law).

    Args:
        rotation: A_E, the controlled frame's axes in I, shape (3, 3).
        position: p_E, shape (3,) [m].
        target: The desired pose.
        split: The task's linear and angular rows.
        position_limit: e_Lmax [m] of eq. (34); ``inf`` disables it.
        orientation_limit: e_Amax [-] of eq. (35); ``inf`` disables it.
    """
    error = pose_error(rotation, position, target.rotation, target.position)
    task_position = error.position[as_index(split.linear_axes)]
    position_squared, axes_squared = squared_norm(task_position), squared_norm(error.axes)
    linear = saturate_position(task_position, position_limit, position_squared)
    angular = saturate_orientation(error, orientation_limit, axes_squared)[
        as_index(split.angular_axes)
    ]
    return TaskError(
        error, linear, angular, position_squared, axes_squared, split.stack(linear, angular)
    )


def lyapunov(state: State, errors: TaskError, split: TaskSplit, kL: float, kA: float) -> float:
    """W(k) = k_L e_Lᵀe_L + ½ k_A E_AᵀE_A + θ̇ᵀH*θ̇ (eq. (22)) [J].

    Uses the unsaturated errors: e_L on the task's linear axes and the full
    9-vector E_A (for a planar task whose frame stays in the plane only the
    in-plane axes differ, so E_A is already "on the task"). The orientation
    term is dropped for a task without angular rows.

    Args:
        state: The measured state (uses θ̇ and H*).
        errors: The task errors of :func:`task_error`.
        split: The task's linear and angular rows.
        kL: Position stiffness k_L [N/m].
        kA: Orientation stiffness k_A [N·m].
    """
    theta_dot = state.theta_dot
    kinetic = theta_dot.dot(state.reduced_inertia).dot(theta_dot)
    return pose_energy(errors, split, kL, kA) + float(kinetic)


def pose_energy(errors: TaskError, split: TaskSplit, kL: float, kA: float) -> float:
    """k_L e_Lᵀe_L + ½ k_A E_AᵀE_A, the pose part of W(k) (eq. (22)) [J].

    With the unsaturated errors of :func:`lyapunov` (e_L on the task's linear
    axes, the full E_A; no orientation term without angular rows).

    Args:
        errors: The task errors of :func:`task_error` or :func:`pose_task_error`.
        split: The task's linear and angular rows.
        kL: Position stiffness k_L [N/m].
        kA: Orientation stiffness k_A [N·m].
    """
    orientation = errors.axes_squared if split.angular_rows else 0.0
    return kL * errors.position_squared + 0.5 * kA * orientation


def sampled_damping_margin(
    reduced_inertia: np.ndarray, gjm: np.ndarray, damping: np.ndarray, period: float
) -> float:
    """μ = T λ_max(H*⁻¹ J*ᵀ K J*), the sampled damping margin (§damping-margin) [-].

    The eigenvalues of H*⁻¹ J*ᵀKJ* are those of the symmetric-definite pencil
    (J*ᵀKJ*, H*): with the Cholesky factor H* = LLᵀ, those of the symmetric
    L⁻¹ J*ᵀKJ* L⁻ᵀ. On a zero-order-hold plant the damping loop is stable only
    while μ < 2. Computed by ``gjmctl._native.damping_margin`` (Eigen's
    generalized self-adjoint solver) where the module is built, else by
    :func:`python_damping_margin`, the reference it is tested against.

    Args:
        reduced_inertia: H*, symmetric positive definite, shape (n, n) [kg·m²].
        gjm: J*, shape (rows, n).
        damping: diag(K_L, K_A) in task-row order, shape (rows, rows).
        period: Sampling period T > 0 [s].

    Raises:
        GainError: ``period`` is not a positive finite time.
        ControllerError: H* is not positive definite, or the sizes disagree.
    """
    if not (math.isfinite(period) and period > 0.0):
        raise GainError(f"period must be a positive finite time [s], got {period!r}")
    if compiled is None:
        return python_damping_margin(reduced_inertia, gjm, damping, period)
    try:
        return compiled.damping_margin(reduced_inertia, gjm, damping, period)
    except ValueError as error:  # H* not positive definite, or the sizes disagree
        raise ControllerError(f"the sampled damping margin cannot be computed: {error}") from error


def python_damping_margin(
    reduced_inertia: np.ndarray, gjm: np.ndarray, damping: np.ndarray, period: float
) -> float:
    """:func:`sampled_damping_margin` in NumPy: T λ_max(L⁻¹ J*ᵀKJ* L⁻ᵀ), H* = LLᵀ [-]."""
    factor = np.linalg.cholesky(reduced_inertia)
    half = np.linalg.solve(factor, gjm.T @ damping @ gjm)  # L⁻¹ J*ᵀKJ*
    symmetric = np.linalg.solve(factor, half.T)  # L⁻¹ (L⁻¹ J*ᵀKJ*)ᵀ = L⁻¹ J*ᵀKJ* L⁻ᵀ
    return period * float(np.linalg.eigvalsh(symmetric)[-1])
