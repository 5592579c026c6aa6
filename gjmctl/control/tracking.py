"""The variable-gain tracking law (eq. (38)).

Law (18) with gains scheduled by how fast the target moves:

    k_β(k) = k_β {1 + α_β ρ_β(k)},   K_β(k) = K_β {1 − γ_β ρ_β(k)}   (β = L, A),
    ρ_L(k) = ‖v_d(k)‖ / v_dmax,      ρ_A(k) = ‖ω_d(k)‖ / ω_dmax,

so the position gain rises and the damping falls while the desired motion is
fast. ``ρ_β = 0`` when the maximum is 0 (a target that never moves or never
turns). ρ is clipped to [0, 1] — it cannot exceed 1 when v_dmax, ω_dmax are
the trajectory's maxima, and the clip keeps K_β(k) positive definite if they
are not.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from gjmctl.control.base import Target
from gjmctl.control.gains import nonnegative_scalar, unit_interval
from gjmctl.control.transpose import Gains, TransposeLaw
from gjmctl.robot import Robot

if TYPE_CHECKING:
    from gjmctl.trajectory import Trajectory


class SpeedRatios(NamedTuple):
    """The speed ratios of eq. (38) at one instant."""

    linear: float
    """ρ_L = ‖v_d‖ / v_dmax, in [0, 1] [-]."""
    angular: float
    """ρ_A = ‖ω_d‖ / ω_dmax, in [0, 1] [-]."""


class TrackingLaw(TransposeLaw):
    """Variable-gain transpose-GJM law (eq. (38)).

    Args:
        robot: The robot.
        kL: Nominal position stiffness k_L > 0 [N/m].
        kA: Nominal orientation stiffness k_A > 0 [N·m].
        KL: Nominal linear damping K_L (SPD; scalar, diagonal or matrix) [N·s/m].
        KA: Nominal angular damping K_A (SPD; scalar, diagonal or matrix) [N·m·s/rad].
        alphaL: α_L ≥ 0, stiffness increase at full linear speed [-].
        alphaA: α_A ≥ 0, stiffness increase at full angular speed [-].
        gammaL: γ_L in [0, 1), damping decrease at full linear speed [-].
        gammaA: γ_A in [0, 1), damping decrease at full angular speed [-].
        v_max: v_dmax ≥ 0, the largest desired linear speed [m/s].
        w_max: ω_dmax ≥ 0, the largest desired angular speed [rad/s].
        eL_max: e_Lmax of eq. (34) [m]; ``inf``: none.
        eA_max: e_Amax of eq. (35) [-]; ``inf``: none.
        joint_damping: Joint damping D (§joint-damping; not scheduled): one
            d ≥ 0 for every joint or one per joint [N·m·s/rad]; 0: off.

    Raises:
        GainError: A gain, ratio or maximum is invalid; the message names it.
    """

    def __init__(
        self,
        robot: Robot,
        kL: float,
        kA: float,
        KL: float | np.ndarray,
        KA: float | np.ndarray,
        alphaL: float,
        alphaA: float,
        gammaL: float,
        gammaA: float,
        v_max: float,
        w_max: float,
        eL_max: float = np.inf,
        eA_max: float = np.inf,
        joint_damping: float | Sequence[float] | np.ndarray = 0.0,
    ) -> None:
        super().__init__(robot, kL, kA, KL, KA, eL_max, eA_max, joint_damping)
        self.alphaL = nonnegative_scalar(alphaL, "alphaL")
        self.alphaA = nonnegative_scalar(alphaA, "alphaA")
        self.gammaL = unit_interval(gammaL, "gammaL")
        self.gammaA = unit_interval(gammaA, "gammaA")
        self.v_max = nonnegative_scalar(v_max, "v_max", "m/s")
        self.w_max = nonnegative_scalar(w_max, "w_max", "rad/s")

    @classmethod
    def for_trajectory(
        cls, robot: Robot, trajectory: Trajectory, **gains: float | np.ndarray
    ) -> TrackingLaw:
        """The law with v_dmax, ω_dmax taken from ``trajectory``'s analytic maxima.

        Args:
            robot: The robot.
            trajectory: The desired motion; gives v_dmax and ω_dmax.
            **gains: The other arguments of :class:`TrackingLaw`, by name.
        """
        return cls(
            robot,
            v_max=trajectory.max_linear_speed,
            w_max=trajectory.max_angular_speed,
            **gains,
        )

    def speed_ratios(self, target: Target) -> SpeedRatios:
        """ρ_L, ρ_A of eq. (38) for the desired velocities of ``target``."""
        return SpeedRatios(
            linear=_ratio(float(np.linalg.norm(target.linear_velocity)), self.v_max),
            angular=_ratio(float(np.linalg.norm(target.angular_velocity)), self.w_max),
        )

    def kernel_arguments(self) -> dict[str, Any]:
        """This law as the compiled ``TaskLaw``'s arguments: law (18)'s and the schedule (38)."""
        return {
            **super().kernel_arguments(),
            "alpha_linear": self.alphaL,
            "alpha_angular": self.alphaA,
            "gamma_linear": self.gammaL,
            "gamma_angular": self.gammaA,
            "max_linear_speed": self.v_max,
            "max_angular_speed": self.w_max,
        }

    def gains_at(self, target: Target) -> Gains:
        """k_L(k), k_A(k), K_L(k), K_A(k) of eq. (38) for ``target``."""
        rho = self.speed_ratios(target)
        nominal = self.gains
        return Gains(
            position_stiffness=nominal.position_stiffness * (1.0 + self.alphaL * rho.linear),
            orientation_stiffness=nominal.orientation_stiffness * (1.0 + self.alphaA * rho.angular),
            linear_damping=nominal.linear_damping * (1.0 - self.gammaL * rho.linear),
            angular_damping=nominal.angular_damping * (1.0 - self.gammaA * rho.angular),
        )


def _ratio(speed: float, maximum: float) -> float:
    return 0.0 if maximum == 0.0 else min(speed / maximum, 1.0)
