"""Discrete disturbance observer of the wrench on a robot's object share (eqs. (49)(50)).

Robot h's two-rate model (47) has state ζʰ = [ξ_0; θ̇ʰ] and input uʰ = [fʰ; τʰ],
where fʰ is the wrench the *other* robots exert on robot h's share of the
object. It cannot be measured, so it is estimated from the model mismatch on
the object rows (49):

    H̄_0ʰ ξ̇_0 = fʰ + H̄_0ʰ ξ̇_0d,        H̄_0ʰ = A_h diag(m_0 E, I_0),

where ξ̇_0d is the object acceleration robot h's own model accounts for. The
cooperative loop (:mod:`gjmctl.coop.two_rate`, "Observer input") takes it
from the model residual on the measured motion, which makes the estimate
unbiased; the literal reading, the acceleration (47) predicts with fʰ = 0,
is biased by the robot's own inertia loading the object rows (measured there). The mismatch
``m = H̄_0ʰ (ξ̇_0 − ξ̇_0d)`` is passed through the first-order low-pass filter
``1 / (1 + T_f s)`` (Godler et al. 2002).

Derivation of the difference equation (the source's (50) is garbled). Sampled
at T1 with the filter input held over each period (zero-order hold), the
filter ``T_f ẏ + y = m`` becomes exactly

    y(k1) = a y(k1−1) + (1 − a) m(k1),        a = exp(−T1 / T_f).

ξ̇_0 is not measured either; the backward difference of the measured object
twist over one period stands in for it, ``ξ̇_0(k1) ≈ {ξ_0(k1) − ξ_0(k1−1)}/T1``,
and ξ̇_0d is the model's prediction made for that same period (at k1−1).
Hence

    f̂(k1) = a f̂(k1−1) + (1 − a) H̄_0 [{ξ_0(k1) − ξ_0(k1−1)}/T1 − ξ̇_0d(k1−1)].

Its gain at zero frequency is exactly 1 (a constant wrench is estimated
without bias) and its step response is ``1 − a^k``: 63.2 % after T_f. The
visible structure of the source's (50) — a decay e^{−T1/Tf}, a
(1 − e^{−T1/Tf}) H̄_0 ξ̇_0d(k1−1) term and an H̄_0-weighted combination of
ξ_0(k1) and ξ_0(k1−1) — is the same; its exact coefficients could not be
recovered, and this form is the one whose DC gain is 1.
"""

from __future__ import annotations

import math

import numpy as np

from gjmctl.exceptions import ObserverError


def nominal_share_inertia(share: np.ndarray, mass: float, inertia: np.ndarray) -> np.ndarray:
    """H̄_0ʰ = A_h diag(m_0 E, I_0) (eq. (49)), shape (6, 6) [kg, kg·m²].

    Args:
        share: A_h, a diagonal 6×6 matrix (or its 6 diagonal entries).
        mass: Object mass m_0 [kg].
        inertia: Object rotational inertia I_0 about its CoM in I, shape (3, 3) [kg·m²].
    """
    share = np.asarray(share, dtype=float)
    share = np.diag(share) if share.ndim == 1 else share
    body = np.zeros((6, 6))
    body[:3, :3] = mass * np.eye(3)
    body[3:, 3:] = inertia
    return share @ body


class DisturbanceObserver:
    """First-order low-pass disturbance observer, discretized at T1 (eqs. (49)(50)).

    Args:
        nominal_inertia: H̄_0ʰ, shape (6, 6) [kg, kg·m²] (see :func:`nominal_share_inertia`).
        fast_period: T1 > 0 [s].
        time_constant: T_f > 0 [s] (the paper: 1 s).
        rows: Which of the 6 wrench rows are estimated (planar tasks:
            (0, 1, 5)); the others stay zero.
    """

    def __init__(
        self,
        nominal_inertia: np.ndarray,
        fast_period: float,
        time_constant: float,
        rows: tuple[int, ...] = (0, 1, 2, 3, 4, 5),
    ) -> None:
        for name, value in (("fast_period T1", fast_period), ("time_constant Tf", time_constant)):
            if not (np.isfinite(value) and value > 0.0):
                raise ObserverError(f"{name} must be a positive time [s], got {value!r}")
        self.nominal_inertia = np.asarray(nominal_inertia, dtype=float)
        if self.nominal_inertia.shape != (6, 6):
            raise ObserverError(
                f"nominal_inertia must have shape (6, 6), got {self.nominal_inertia.shape}"
            )
        self.fast_period = float(fast_period)
        self.decay = float(np.exp(-fast_period / time_constant))
        """a = exp(−T1/T_f)."""
        self._mask = np.zeros(6)
        self._mask[list(rows)] = 1.0
        self.estimate = np.zeros(6)
        """f̂(k1): the current wrench estimate [N, N·m], world axes, about the object CoM."""

    def begin(self) -> None:
        """Start from f̂ = 0, as the filter of (50) does."""
        self.estimate = np.zeros(6)

    def update(
        self,
        twist: np.ndarray,
        previous_twist: np.ndarray,
        predicted_acceleration: np.ndarray,
    ) -> np.ndarray:
        """One T1 step of (50); returns the new estimate f̂(k1).

        Args:
            twist: ξ_0(k1), the measured object CoM twist [m/s, rad/s].
            previous_twist: ξ_0(k1−1).
            predicted_acceleration: ξ̇_0d(k1−1), the object acceleration robot h's
                model accounts for over the last period [m/s², rad/s²].
        """
        acceleration = (np.asarray(twist) - np.asarray(previous_twist)) / self.fast_period
        mismatch = self.nominal_inertia @ (acceleration - np.asarray(predicted_acceleration))
        self.estimate = self.decay * self.estimate + (1.0 - self.decay) * mismatch * self._mask
        return self.estimate


def first_order_filter(values: np.ndarray, step: float, time_constant: float) -> np.ndarray:
    """The observer's filter ``1 / (1 + T_f s)`` applied to a sampled signal, from zero.

    ``y(0) = 0`` and ``y(k) = a y(k−1) + (1 − a) x(k)``, ``a = exp(−step / T_f)``:
    the recursion of (50). Applied to the recorded true wrench
    (``share_wrench``, sampled at T) it gives what f̂ʰ should read.

    Args:
        values: x(k) along axis 0 (its first row is not used).
        step: Sampling step [s].
        time_constant: T_f > 0 [s].
    """
    decay = math.exp(-step / time_constant)
    values = np.asarray(values, dtype=float)
    filtered = np.zeros_like(values)
    for k in range(1, len(values)):
        filtered[k] = decay * filtered[k - 1] + (1.0 - decay) * values[k]
    return filtered
