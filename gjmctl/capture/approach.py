"""The approach: the hand follows a grasp frame on the tumbling target, predicted from its flight.

Until the hand touches it the target flies torque-free, so where each of its points will be
is known from its state now (:meth:`FreeTarget.fly`, predicted once at the control
instants). The grasp frame is a point on the target's surface, its outward normal and the
hand's attitude relative to the target, all fixed in the target's body; the hand's desired
pose is that frame lifted off the surface along the normal by a standoff s(t) that closes
from ``start`` to ``end`` over ``duration`` with a quintic (no jump of its rate or
acceleration at either end), then stays at ``end`` (docs/theory.md#approach):

    p_d(t) = c(t) + R(t) (r + s(t) n),    A_d(t) = R(t) R(0)ᵀ A_E(0),
    v_d(t) = ċ(t) + ω(t) × R(t)(r + s(t) n) + ṡ(t) R(t) n,    ω_d(t) = ω(t),

with c, R, ω the target's centre, attitude and angular velocity and r, n the grasp point and
normal in its body. That desired motion, twist included, is the prediction the tracking law
(38) follows: its gains are scheduled on |v_d| and |ω_d| (:class:`~gjmctl.TrackingLaw`), and
with its damping on the absolute twist the hand lags the frame by about K_L v_d / k_L; an
``end`` below the hand's own radius presses the hand into the face by that lag.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gjmctl.capture.target import FreeTarget
from gjmctl.control.base import Target
from gjmctl.exceptions import TrajectoryError
from gjmctl.plant import PlantState


def quintic(fraction: float) -> tuple[float, float]:
    """The rest-to-rest quintic σ(x) = 10x³ − 15x⁴ + 6x⁵ and dσ/dx, with x clipped to [0, 1]."""
    x = min(max(fraction, 0.0), 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x), 30.0 * x * x * (1.0 - x) ** 2


class GraspApproach:
    """The desired pose and twist of the hand at each control instant of an approach (module doc).

    Args:
        target: The flying target.
        state: Its state at t = 0 (:meth:`FreeTarget.state`).
        point: The grasp point r on its surface, body frame, shape (3,) [m].
        normal: The outward normal n there, body frame, shape (3,) (normalized here).
        hand_rotation: A_E(0), the hand's attitude at t = 0, shape (3, 3).
        start: The standoff at t = 0: the hand frame's distance from the grasp point along n [m].
        end: The standoff from ``duration`` on [m].
        duration: How long the standoff takes to close [s].
        period: T, the control period [s].
        horizon: How far the prediction runs [s] (its last instant is held beyond).

    Raises:
        TrajectoryError: ``normal`` is not a nonzero 3-vector, ``start`` or ``end`` is not
            finite, or ``duration``, ``period`` or ``horizon`` is not positive.
    """

    def __init__(
        self,
        target: FreeTarget,
        state: PlantState,
        point: np.ndarray,
        normal: np.ndarray,
        hand_rotation: np.ndarray,
        start: float,
        end: float,
        duration: float,
        period: float,
        horizon: float,
    ) -> None:
        normal = np.asarray(normal, dtype=float)
        if normal.shape != (3,) or not np.linalg.norm(normal) > 0.0:
            raise TrajectoryError(f"the grasp normal must be a nonzero 3-vector, got {normal!r}")
        for name, value in (("start", start), ("end", end)):
            if not np.isfinite(value):
                raise TrajectoryError(
                    f"the approach's {name} standoff must be finite [m], got {value!r}"
                )
        for name, value in (("duration", duration), ("period", period), ("horizon", horizon)):
            if not value > 0.0:
                raise TrajectoryError(f"the approach {name} must be positive [s], got {value!r}")
        self.point = np.asarray(point, dtype=float)
        self.normal = normal / np.linalg.norm(normal)
        self.start, self.end, self.duration, self.period = start, end, duration, period
        flight = [state]
        for _ in range(round(horizon / period)):
            flight.append(target.fly(flight[-1], period))
        self.flight = flight
        first = _attitude(state)
        self.relative = first.T @ np.asarray(hand_rotation, dtype=float)  # R(0)ᵀ A_E(0)

    def standoff(self, time: float) -> tuple[float, float]:
        """s(t) [m] and ṡ(t) [m/s]."""
        shape, rate = quintic(time / self.duration)
        closing = self.end - self.start
        return self.start + closing * shape, closing * rate / self.duration

    def at(self, k: int) -> Target:
        """The hand's desired pose and twist at the control instant kT (eq. (36)(37))."""
        flying = self.flight[min(k, len(self.flight) - 1)]
        rotation = _attitude(flying)
        spin = rotation @ flying.v[3:]
        standoff, closing = self.standoff(k * self.period)
        arm = rotation @ (self.point + standoff * self.normal)
        velocity = rotation @ flying.v[:3] + np.cross(spin, arm) + closing * rotation @ self.normal
        return Target(rotation @ self.relative, flying.q[:3] + arm, velocity, spin)

    def max_speeds(self) -> tuple[float, float]:
        """v_dmax [m/s] and ω_dmax [rad/s] over the prediction, for law (38)'s ρ."""
        targets = [self.at(k) for k in range(len(self.flight))]
        return (
            max(float(np.linalg.norm(t.linear_velocity)) for t in targets),
            max(float(np.linalg.norm(t.angular_velocity)) for t in targets),
        )


def _attitude(state: PlantState) -> np.ndarray:
    """The target's body axes in the inertial frame, from its free-flyer configuration."""
    return pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
