"""The basic transpose-GJM law (eq. (18)) with the error saturations (34)(35).

    τ_d(k) = J_L*ᵀ(k){k_L ē_L(k) − K_L v_E(k)} + J_A*ᵀ(k){k_A ē_A(k) − K_A ω_E(k)}

with ``v_E = J_L* θ̇``, ``ω_E = J_A* θ̇`` (eq. (5)(6)): the measured joint rates
through the GJM, which equal the controlled-frame twist at zero momentum. On
the task rows this reads

    τ_d(k) = J*ᵀ(k) {K_e ē(k) − K_d ξ(k)},   K_e = diag(k_L E, k_A E),
    K_d = diag(K_L, K_A),   ē = [ē_L; ē_A],   ξ = [v_E; ω_E] = J* θ̇.

No inverse of the GJM is needed, so the law stays bounded through singular
configurations (§inverse-law). An optional joint damping D = diag(d_i) adds
−D θ̇, which damps a redundant arm's self-motion (§joint-damping).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.control.gains import positive_scalar, saturation_limit, spd_matrix
from gjmctl.control.joint_damping import joint_damped_margin, joint_damping_matrix
from gjmctl.control.task import TaskError, TaskSplit, lyapunov, split_task, task_error
from gjmctl.dynamics import State
from gjmctl.robot import Robot


class Gains(NamedTuple):
    """The gains of law (18) at one instant (constant, or scheduled by eq. (38))."""

    position_stiffness: float
    """Position stiffness k_L [N/m]."""
    orientation_stiffness: float
    """Orientation stiffness k_A [N·m]."""
    linear_damping: np.ndarray
    """Linear damping K_L, shape (linear rows, linear rows) [N·s/m]."""
    angular_damping: np.ndarray
    """Angular damping K_A, shape (angular rows, angular rows) [N·m·s/rad]."""


class TaskGains(NamedTuple):
    """The gains of law (18) as task-space matrices (task-row order)."""

    stiffness: np.ndarray
    """K_e = diag(k_L E, k_A E), shape (rows, rows) [N/m, N·m]."""
    damping: np.ndarray
    """K_d = diag(K_L, K_A), shape (rows, rows) [N·s/m, N·m·s/rad]."""


def task_gains(split: TaskSplit, gains: Gains) -> TaskGains:
    """``gains`` as the block-diagonal stiffness K_e and damping K_d of the task rows."""
    linear, angular = len(split.linear_rows), len(split.angular_rows)
    stiffness = split.block_diag(
        gains.position_stiffness * np.eye(linear), gains.orientation_stiffness * np.eye(angular)
    )
    damping = split.block_diag(gains.linear_damping, gains.angular_damping)
    return TaskGains(stiffness, damping)


class TransposeLaw(Controller):
    """Basic transpose-GJM law (eq. (18)), saturations (34)(35) optional.

    Args:
        robot: The robot; its task rows fix the sizes of K_L and K_A.
        kL: Position stiffness k_L > 0 [N/m].
        kA: Orientation stiffness k_A > 0 [N·m].
        KL: Linear damping K_L, symmetric positive definite, of the task's
            linear dimension (3 spatial, 2 planar): a scalar, a diagonal or a
            matrix [N·s/m].
        KA: Angular damping K_A, likewise, of the angular dimension (3 spatial,
            1 planar) [N·m·s/rad].
        eL_max: Position-error saturation e_Lmax > 0 of eq. (34) [m]; ``inf``: none.
        eA_max: Orientation-error saturation e_Amax > 0 of eq. (35) [-]; ``inf``: none.
        joint_damping: Joint damping D = diag(d_i) of §joint-damping: one
            d ≥ 0 for every joint or one per joint [N·m·s/rad]; 0: off.

    Raises:
        GainError: A gain or limit is invalid; the message names it.
    """

    def __init__(
        self,
        robot: Robot,
        kL: float,
        kA: float,
        KL: float | np.ndarray,
        KA: float | np.ndarray,
        eL_max: float = np.inf,
        eA_max: float = np.inf,
        joint_damping: float | Sequence[float] | np.ndarray = 0.0,
    ) -> None:
        self.robot = robot
        self.split = split_task(robot.rows)
        self.gains = Gains(
            position_stiffness=positive_scalar(kL, "kL", "N/m"),
            orientation_stiffness=positive_scalar(kA, "kA", "N·m"),
            linear_damping=spd_matrix(KL, "KL", len(self.split.linear_rows), "N·s/m"),
            angular_damping=spd_matrix(KA, "KA", len(self.split.angular_rows), "N·m·s/rad"),
        )
        """The constant gains k_L, k_A, K_L, K_A as validated."""
        self.eL_max = saturation_limit(eL_max, "eL_max", "m")
        """e_Lmax of eq. (34) [m]."""
        self.eA_max = saturation_limit(eA_max, "eA_max")
        """e_Amax of eq. (35) [-]."""
        self.joint_damping = joint_damping_matrix(joint_damping, robot.n)
        """D = diag(d_i) of §joint-damping, shape (n, n) [N·m·s/rad]; zeros when off."""
        self.damps_joints = bool(self.joint_damping.any())
        """Whether D ≠ 0 (when it is zero the law skips the term and μ is unchanged)."""
        self._task_gains = task_gains(self.split, self.gains)

    def gains_at(self, target: Target) -> Gains:
        """The gains used against ``target``: the constant ones for law (18)."""
        return self.gains

    def task_gains(self, gains: Gains) -> TaskGains:
        """``gains`` in task-row order (:func:`task_gains`; made once for the constant gains)."""
        return self._task_gains if gains is self.gains else task_gains(self.split, gains)

    def command(self, state: State, target: Target) -> ControlOutput:
        """τ_d(k) of eq. (18) for the measured ``state`` and the ``target`` at kT.

        Returns:
            The torque [N·m], the unsaturated pose error and W(k) of eq. (22)
            (see :meth:`lyapunov`).
        """
        gains = self.gains_at(target)
        errors = task_error(state, target, self.split, self.eL_max, self.eA_max)
        return ControlOutput(
            torque=self.torque(state, errors, gains),
            error=errors.error,
            lyapunov=self.lyapunov(state, errors, gains),
        )

    def torque(self, state: State, errors: TaskError, gains: Gains) -> np.ndarray:
        """The torque of eq. (18), less D θ̇ (§joint-damping), with the given task errors and gains.

        Returns:
            τ_d [N·m].
        """
        gjm = state.gjm
        twist = gjm @ state.theta_dot  # ξ = [v_E; ω_E] on the task rows, eq. (5)(6)
        torque = transpose_torque(gjm, twist, errors, self.task_gains(gains))
        return self.damp_joints(torque, state.theta_dot)

    def damp_joints(self, torque: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """``torque`` − D θ̇ (§joint-damping) [N·m]; ``torque`` itself when D = 0."""
        return torque - self.joint_damping @ theta_dot if self.damps_joints else torque

    def lyapunov(self, state: State, errors: TaskError, gains: Gains) -> float:
        """W(k) of eq. (22) with the gains k_L, k_A in use [J] (see :func:`lyapunov`)."""
        return lyapunov(
            state, errors, self.split, gains.position_stiffness, gains.orientation_stiffness
        )

    def damping_margin(self, state: State, period: float, target: Target | None = None) -> float:
        """Sampled damping margin μ(k) = T λ_max(H*⁻¹ J*ᵀ diag(K_L, K_A) J*) (§damping-margin).

        The generalized eigenvalue problem of the pair (J*ᵀKJ*, H*) is made
        symmetric with the Cholesky factor H* = LLᵀ: the eigenvalues are those
        of L⁻¹ J*ᵀ K J* L⁻ᵀ. On a zero-order-hold plant the damping loop is
        stable only while μ < 2. With joint damping D, J*ᵀKJ* + D replaces
        J*ᵀKJ* (§joint-damping).

        Args:
            state: The measured state (uses J* and H*).
            period: Sampling period T > 0 [s].
            target: With a target, the damping scheduled for it (eq. (38));
                without, the nominal K_L, K_A (the largest damping, so the
                conservative margin).

        Returns:
            μ(k) [-].
        """
        return self.margin(state.reduced_inertia, state.gjm, period, target)

    def margin(
        self,
        reduced_inertia: np.ndarray,
        gjm: np.ndarray,
        period: float,
        target: Target | None = None,
    ) -> float:
        """μ from an H* and a GJM already computed (J* of one robot, or a robot's Jʰ) [-].

        See :meth:`damping_margin`; D enters only when it is not zero.
        """
        gains = self.gains if target is None else self.gains_at(target)
        damping = self.task_gains(gains).damping
        joint_damping = self.joint_damping if self.damps_joints else None
        return joint_damped_margin(reduced_inertia, gjm, damping, joint_damping, period)

    def kernel_arguments(self) -> dict[str, Any]:
        """This law as the keyword arguments of the compiled ``gjmctl._native.TaskLaw``.

        The compiled law (native/task_law.cpp) is the arithmetic of :meth:`command`
        and :meth:`damping_margin` in C++, for the compiled control period
        (:mod:`gjmctl.sim.compiled`); law (18) is (38) with no schedule.
        """
        split, gains = self.split, self.gains
        return {
            "linear_rows": list(split.linear_rows),
            "angular_rows": list(split.angular_rows),
            "linear_axes": list(split.linear_axes),
            "angular_axes": list(split.angular_axes),
            "position_stiffness": gains.position_stiffness,
            "orientation_stiffness": gains.orientation_stiffness,
            "linear_damping": gains.linear_damping,
            "angular_damping": gains.angular_damping,
            "position_limit": self.eL_max,
            "orientation_limit": self.eA_max,
            "alpha_linear": 0.0,
            "alpha_angular": 0.0,
            "gamma_linear": 0.0,
            "gamma_angular": 0.0,
            "max_linear_speed": 0.0,
            "max_angular_speed": 0.0,
            "joint_damping": self.joint_damping if self.damps_joints else np.zeros((0, 0)),
        }


def transpose_torque(
    gjm: np.ndarray, twist: np.ndarray, errors: TaskError, gains: TaskGains
) -> np.ndarray:
    """τ_d = Jᵀ (K_e ē − K_d ξ) (eq. (18)) for a given GJM [N·m].

    The law without a :class:`~gjmctl.State`: any GJM J (J* of one robot, or a
    robot's distributed Jʰ of eq. (46)) and the controlled frame's twist.

    Args:
        gjm: J on the task rows, shape (rows, n).
        twist: ξ = [v; ω] of the controlled frame on the task rows, shape (rows,)
            [m/s, rad/s] (``J θ̇`` by eq. (5)(6), or a measured twist).
        errors: The (saturated) task errors ē = [ē_L; ē_A] [m, -].
        gains: K_e and K_d in use, in task-row order (:func:`task_gains`).
    """
    return gjm.T @ (gains.stiffness @ errors.task - gains.damping @ twist)
