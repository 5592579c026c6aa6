"""Two-rate conversion of a torque law into joint-velocity commands (eq. (39)(40), (47)(48)).

Joints with velocity servos take rate commands. The torque law still runs at
period T; at the faster period T1 = T/n its torque, held over T, is turned
into rates by integrating a reduced model ``H ζ̇ + c = u`` over one T1 step
(backward Euler, eq. (39)), with H frozen at the last T instant and c taken
at the last T1 instant:

    ζ_d(k1) = ζ(k1−1) − T1 H⁻¹(k){c(k1−1) − u(k)},

whose joint-rate rows are the command θ̇_d(k1) held over T1. Two models use it:

* one robot (eq. (40)): ζ = θ̇, H = H*, c = c*, u = τ (:func:`robot_model`).
  H*(k1) ≈ H*(k) because H* depends on θ only and changes little over T;
  c*(k1) ≈ c*(k1−1) adds O(T1²) per step because c* is quadratic in θ̇;
* robot h of a cooperative system (eqs. (47)(48)): ζ = [ξ_0; θ̇ʰ], H and c
  of robot h plus its share of the object, u = [f̂ʰ; τʰ] with f̂ʰ from the
  disturbance observer (50) (:func:`gjmctl.coop.two_rate.share_model`,
  :class:`gjmctl.coop.two_rate.ShareObserver`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np

from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.control.gains import positive_scalar
from gjmctl.dynamics import State
from gjmctl.exceptions import ControllerError, GainError

#: |T/T1 − n| allowed for T/T1 to count as the whole number n.
WHOLE_RATIO_TOLERANCE = 1e-9


class ReducedModel(NamedTuple):
    """The model ``H ζ̇ + c = u`` a converter integrates, at one measured state."""

    inertia: np.ndarray
    """H, shape (m, m), symmetric positive definite."""
    bias: np.ndarray
    """c, shape (m,)."""
    velocity: np.ndarray
    """ζ, shape (m,); its last n entries are the joint rates θ̇ [rad/s]."""


class DisturbanceEstimator(Protocol):
    """Estimates the leading rows of u that the law does not give (e.g. f̂ʰ of eq. (50))."""

    estimate: np.ndarray

    def observe(self, model: ReducedModel) -> None:
        """Update with the model at the current T1 instant."""

    def begin(self) -> None:
        """Start a run: the estimate it starts from, no earlier model."""


def robot_model(state: State) -> ReducedModel:
    """H*, c*, θ̇ of one robot (eq. (3)): the model of eq. (40)."""
    return ReducedModel(state.reduced_inertia, state.reduced_bias, state.theta_dot)


def whole_substeps(period: float, fast_period: float) -> int:
    """The number of servo steps n = T/T1 per control period (T1 must divide T).

    Raises:
        GainError: A period is not positive, or T/T1 is not a whole number
            (within :data:`WHOLE_RATIO_TOLERANCE`).
    """
    period = positive_scalar(period, "period T", "s")
    fast_period = positive_scalar(fast_period, "rate_period T1", "s")
    ratio = period / fast_period
    substeps = round(ratio)
    if substeps < 1 or abs(ratio - substeps) > WHOLE_RATIO_TOLERANCE:
        raise GainError(
            f"rate_period T1 = {fast_period!r} s must divide period T = {period!r} s a whole "
            f"number of times (T/T1 = {ratio!r}); choose T1 = T/n for a whole number n >= 1"
        )
    return int(substeps)


class TwoRateConverter(Controller):
    """Velocity commands at T1 from a torque law run at T (module doc).

    In the loop: at every T instant, :meth:`command` runs the law and keeps
    its torque and the factored H(k); at every T1 instant,
    :meth:`rate_command` gives θ̇_d(k1) from the state measured at (k1−1)T1.

    Args:
        law: The torque law, evaluated at period T.
        period: Control period T > 0 [s].
        fast_period: Servo period T1 > 0 [s]; T/T1 must be a whole number.
        model: The reduced model at a measurement (default: one robot's
            H*, c*, θ̇, :func:`robot_model`).
        estimator: Supplies the rows of u before the torque (a cooperative
            robot's observer); ``None``: u = τ.

    Raises:
        GainError: A period is not positive, or T/T1 is not a whole number.
    """

    def __init__(
        self,
        law: Any,
        period: float,
        fast_period: float,
        model: Callable[[Any], ReducedModel] = robot_model,
        estimator: DisturbanceEstimator | None = None,
    ) -> None:
        self.law = law
        self.substeps = whole_substeps(period, fast_period)
        """n = T/T1, the number of T1 steps per T step."""
        self.period = float(period)
        """T [s]."""
        self.fast_period = float(fast_period)
        """T1 [s]."""
        self.model = model
        self.estimator = estimator
        self._torque: np.ndarray | None = None
        self._held: Any = None
        self._inverse: np.ndarray | None = None

    def begin(self) -> None:
        """Start a run: no torque held yet, the estimator started afresh."""
        self._torque = self._held = self._inverse = None
        if self.estimator is not None:
            self.estimator.begin()

    @property
    def torque(self) -> np.ndarray | None:
        """τ(k), the torque held since the last T instant [N·m]; ``None`` before the first."""
        return self._torque

    @property
    def estimate(self) -> np.ndarray | None:
        """The estimator's latest estimate (f̂ʰ [N, N·m]), or ``None`` without one."""
        return None if self.estimator is None else self.estimator.estimate

    def command(self, measurement: Any, target: Target) -> ControlOutput:
        """At a T instant k: evaluate the law, keep τ(k) and the measurement of H(k) (held)."""
        output = self.law.command(measurement, target)
        self._torque = np.array(output.torque, dtype=float)
        self._held, self._inverse = measurement, None
        return output

    @property
    def held_inverse(self) -> np.ndarray:
        """H(k)⁻¹ of the last T instant, made from its measurement when first asked for.

        Made on first use, not at kT: a compiled cooperative period inverts H(k) itself
        (:mod:`gjmctl.coop.compiled_servos`). Kept speed trick: 10 % of a ``coop_velocity``
        period (docs/performance.md).

        Raises:
            ControllerError: :meth:`command` has not been called yet.
        """
        if self._held is None:
            raise ControllerError(
                "rate_command() needs a held torque: call command() at the T instant first"
            )
        if self._inverse is None:
            # H(k) is held for the n = T/T1 rate commands of the period: inverted once
            # (symmetric positive definite; condition number ≤ 9.8e3 for robot A over 200
            # random poses, so H⁻¹ x agrees with two triangular solves to ~1e-12 relative).
            self._inverse = np.linalg.inv(self.model(self._held).inertia)
        return self._inverse

    def observe(self, measurement: Any) -> ReducedModel:
        """Feed the estimator the model at this T1 instant (a no-op without one)."""
        model = self.model(measurement)
        if self.estimator is not None:
            self.estimator.observe(model)
        return model

    def rate_command(self, measurement: Any) -> np.ndarray:
        """θ̇_d(k1) from the measurement at (k1−1)T1 (eq. (40) or (48)) [rad/s].

        Raises:
            ControllerError: :meth:`command` has not been called yet.
        """
        inverse = self.held_inverse  # raises before the first command()
        model = self.observe(measurement)
        u = (
            self._torque
            if self.estimator is None
            else np.concatenate([self.estimator.estimate, self._torque])
        )
        step = inverse @ (model.bias - u)  # H⁻¹(k)(c − u)
        n = self._torque.size
        return model.velocity[-n:] - self.fast_period * step[-n:]

    def damping_margin(
        self, measurement: Any, period: float, target: Target | None = None
    ) -> float:
        """μ(k) of the wrapped law at period T."""
        return self.law.damping_margin(measurement, period, target)
