"""Baseline: computed-torque control through the inverse of the GJM (§inverse-law).

The law the transpose law (18) is compared against. It asks for a task
acceleration, maps it to joint accelerations through the inverse of J*, and
realizes them with the reduced dynamics ``H* θ̈ + c* = τ`` (eq. (3)):

    a(k)   = [k_L ē_L + K_L (v_d − v_E);  k_A ē_A + K_A (ω_d − ω_E)]   (task rows)
    θ̈_d(k) = J*⁻¹(k) a(k)                       (J̇* θ̇ neglected; desired acceleration 0)
    τ(k)   = H*(k) θ̈_d(k) + c*(k)

ē_L, ē_A are the (optionally saturated, eq. (34)(35)) errors and
``v_E, ω_E = J* θ̇`` the measured task twist. Near a singular configuration
‖J*⁻¹‖ = 1/σ_min grows without bound and so does the torque. The
damped-least-squares variant replaces J*⁻¹ by ``J*ᵀ(J* J*ᵀ + λ² E)⁻¹``, whose
norm never exceeds 1/(2λ): the torque stays bounded, but the achieved task
acceleration J* θ̈_d no longer equals a near the singularity (accuracy is
lost along the direction of the small singular value).

The gains here have a different meaning from law (18): k_L, k_A are squared
natural frequencies [1/s²] and K_L, K_A damping rates [1/s] of the task-space
error dynamics ``ë + K ė + k e = 0`` that the law imposes away from
singularities.
"""

from __future__ import annotations

import numpy as np

from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.control.gains import nonnegative_scalar, positive_scalar, saturation_limit, spd_matrix
from gjmctl.control.task import as_index, lyapunov, split_task, task_error
from gjmctl.dynamics import State
from gjmctl.exceptions import ControllerError, GainError
from gjmctl.robot import Robot


class InverseLaw(Controller):
    """Computed-torque law through J*⁻¹, or its damped-least-squares variant (§inverse-law).

    Args:
        robot: The robot; its task rows fix the sizes of K_L and K_A.
        kL: Position stiffness k_L > 0 [1/s²].
        kA: Orientation stiffness k_A > 0 [1/s²].
        KL: Linear damping K_L, SPD of the linear task dimension (scalar,
            diagonal or matrix) [1/s].
        KA: Angular damping K_A, SPD of the angular task dimension [1/s].
        damping: DLS damping λ ≥ 0 [task units, m/rad]; 0 uses the plain
            inverse (the right pseudo-inverse J*ᵀ(J*J*ᵀ)⁻¹ for a redundant arm).
        eL_max: e_Lmax of eq. (34) [m]; ``inf``: none.
        eA_max: e_Amax of eq. (35) [-]; ``inf``: none.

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
        damping: float = 0.0,
        eL_max: float = np.inf,
        eA_max: float = np.inf,
    ) -> None:
        self.robot = robot
        self.split = split_task(robot.rows)
        self.kL = positive_scalar(kL, "kL", "1/s²")
        self.kA = positive_scalar(kA, "kA", "1/s²")
        self.KL = spd_matrix(KL, "KL", len(self.split.linear_rows), "1/s")
        self.KA = spd_matrix(KA, "KA", len(self.split.angular_rows), "1/s")
        self.damping = nonnegative_scalar(damping, "damping", "task units")
        """λ of the damped least squares; 0: plain inverse."""
        self.eL_max = saturation_limit(eL_max, "eL_max", "m")
        self.eA_max = saturation_limit(eA_max, "eA_max")
        if self.damping == 0.0 and self.split.size > robot.n:
            raise GainError(
                f"damping must be > 0 for {robot.name}: its GJM has {self.split.size} rows but "
                f"only {robot.n} columns, so J* has no inverse"
            )

    def task_acceleration(self, state: State, target: Target) -> np.ndarray:
        """a(k): the desired task acceleration, in task-row order [m/s², rad/s²]."""
        errors = task_error(state, target, self.split, self.eL_max, self.eA_max)
        return self._acceleration(state, target, errors.linear, errors.angular)

    def joint_acceleration(self, gjm: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """θ̈_d = J*⁻¹ a (λ = 0) or J*ᵀ(J*J*ᵀ + λ²E)⁻¹ a (λ > 0) [rad/s²].

        Raises:
            ControllerError: λ = 0 and J* is exactly singular.
        """
        rows = gjm.shape[0]
        try:
            if self.damping == 0.0 and rows == gjm.shape[1]:
                return np.linalg.solve(gjm, acceleration)
            gram = gjm @ gjm.T + self.damping**2 * np.eye(rows)
            return gjm.T @ np.linalg.solve(gram, acceleration)
        except np.linalg.LinAlgError as exc:
            raise ControllerError(
                "the GJM is singular: the inverse law has no command here (use damping > 0)"
            ) from exc

    def command(self, state: State, target: Target) -> ControlOutput:
        """τ(k) = H* J*⁻¹ a + c* for the measured ``state`` and the ``target`` at kT.

        Returns:
            The torque [N·m], the unsaturated pose error and W(k) of eq. (22)
            evaluated with this law's k_L, k_A (a diagnostic only: W is not a
            Lyapunov function of this law).
        """
        errors = task_error(state, target, self.split, self.eL_max, self.eA_max)
        acceleration = self._acceleration(state, target, errors.linear, errors.angular)
        joint = self.joint_acceleration(state.gjm, acceleration)
        torque = state.reduced_inertia @ joint + state.reduced_bias
        return ControlOutput(
            torque=torque,
            error=errors.error,
            lyapunov=lyapunov(state, errors, self.split, self.kL, self.kA),
        )

    def damping_margin(self, state: State, period: float, target: Target | None = None) -> float:
        """Sampled damping margin of this law: T λ_max(diag(K_L, K_A)) [-] (cf. §damping-margin).

        Away from singularities the law makes the task velocity obey
        ``ė = −K ė``; sampled with a held torque this is stable while the
        margin is below 2. ``state`` and ``target`` are accepted for the same
        call signature as :meth:`TransposeLaw.damping_margin` and unused.
        """
        if not (np.isfinite(period) and period > 0.0):
            raise GainError(f"period must be a positive finite time [s], got {period!r}")
        damping = self.split.block_diag(self.KL, self.KA)
        return period * float(np.linalg.eigvalsh(damping)[-1])

    def _acceleration(
        self, state: State, target: Target, linear: np.ndarray, angular: np.ndarray
    ) -> np.ndarray:
        split = self.split
        twist = state.gjm @ state.theta_dot
        desired_linear = np.asarray(target.linear_velocity, float)[as_index(split.linear_axes)]
        desired_angular = np.asarray(target.angular_velocity, float)[as_index(split.angular_axes)]
        return split.stack(
            self.kL * linear + self.KL @ (desired_linear - twist[split.linear]),
            self.kA * angular + self.KA @ (desired_angular - twist[split.angular]),
        )
