"""Two-rate conversion of a torque law into joint-velocity commands (method.md §6, eq. (40)).

Joints with velocity servos take rate commands. The torque law still runs at
period T; at the faster period T1 = T/n its torque τ(k), held over T, is
turned into rates by integrating the reduced dynamics ``H* θ̈ + c* = τ`` over
one T1 step (backward Euler, eq. (39)):

    θ̇(k1) = θ̇(k1−1) − T1 H*⁻¹(k1){c*(k1) − τ(k1)}.

Two approximations make this computable at instant k1−1, before θ̇(k1) is
known:

* H*(k1) ≈ H*(k): the reduced inertia of the last T instant, which changes
  little over one T (it depends on θ only);
* c*(k1) ≈ c*(k1−1): the reduced bias measured at the last T1 instant. c* is
  quadratic in θ̇ and changes by O(T1) over one T1 step, so the error it adds
  to θ̇_d(k1) is O(T1²) per step.

This gives eq. (40):

    θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k){c*(k1−1) − τ(k)},

with θ̇(k1−1) and c*(k1−1) from the state measured at (k1−1)T1.
"""

from __future__ import annotations

import numpy as np

from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.control.gains import positive_scalar
from gjmctl.dynamics import State
from gjmctl.exceptions import ControllerError, GainError

#: |T/T1 − n| allowed for T/T1 to count as the whole number n.
WHOLE_RATIO_TOLERANCE = 1e-9


class TwoRateConverter:
    """Velocity commands at T1 from a torque law run at T (method.md eq. (40)).

    Use it in the loop as::

        at every T instant k:     output = converter.hold(state, target)
        at every T1 instant k1:   theta_dot_d = converter.rate_command(state_at_k1_minus_1)

    Args:
        law: The torque law (e.g. :class:`~gjmctl.control.TransposeLaw` or
            :class:`~gjmctl.control.TrackingLaw`), evaluated at period T.
        period: Control period T > 0 [s].
        fast_period: Servo period T1 > 0 [s]; T/T1 must be a whole number n
            (within 1e-9).

    Raises:
        GainError: A period is not positive, or T/T1 is not a whole number.
    """

    def __init__(self, law: Controller, period: float, fast_period: float) -> None:
        self.law = law
        self.period = positive_scalar(period, "period T", "s")
        """T [s]."""
        self.fast_period = positive_scalar(fast_period, "fast_period T1", "s")
        """T1 [s]."""
        ratio = self.period / self.fast_period
        substeps = round(ratio)
        if substeps < 1 or abs(ratio - substeps) > WHOLE_RATIO_TOLERANCE:
            raise GainError(
                f"fast_period T1 = {fast_period!r} s must divide period T = {period!r} s a whole "
                f"number of times (T/T1 = {ratio!r}); choose T1 = T/n for a whole number n >= 1"
            )
        self.substeps = int(substeps)
        """n = T/T1, the number of T1 steps per T step."""
        self._torque: np.ndarray | None = None
        self._factor: np.ndarray | None = None

    @property
    def torque(self) -> np.ndarray | None:
        """τ(k), the torque held since the last T instant [N·m]; ``None`` before the first."""
        return self._torque

    def hold(self, state: State, target: Target) -> ControlOutput:
        """At a T instant k: evaluate the wrapped law and keep τ(k) and H*(k).

        Args:
            state: The state measured at kT.
            target: The target at kT.

        Returns:
            The wrapped law's output at kT (its torque is τ(k)).
        """
        output = self.law.command(state, target)
        self._torque = np.array(output.torque, dtype=float)
        self._factor = np.linalg.cholesky(state.reduced_inertia)  # H*(k) = LLᵀ
        return output

    def rate_command(self, state: State) -> np.ndarray:
        """At a T1 instant: the rate command θ̇_d(k1) of eq. (40) [rad/s].

        Args:
            state: The state measured at the last T1 instant, (k1−1)T1 (its
                θ̇ and c* are used).

        Returns:
            θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k){c*(k1−1) − τ(k)}, shape (n,) [rad/s].

        Raises:
            ControllerError: :meth:`hold` has not been called yet.
        """
        if self._torque is None or self._factor is None:
            raise ControllerError(
                "rate_command() needs a held torque: call hold() at the T instant first"
            )
        rhs = state.reduced_bias - self._torque
        factor = self._factor
        step = np.linalg.solve(factor.T, np.linalg.solve(factor, rhs))  # H*⁻¹(k) rhs
        return state.theta_dot - self.fast_period * step

    def damping_margin(self, state: State, target: Target | None = None) -> float:
        """μ(k) of the wrapped law at period T (method.md §10)."""
        return self.law.damping_margin(state, self.period, target)
