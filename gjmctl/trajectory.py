"""Desired trajectories of the controlled frame (§tracking, eqs. (36)(37)).

A :class:`Trajectory` gives, at any time t, the desired pose (A_T, p_T) and
twist (v_d, ω_d) of the controlled frame as a :class:`~gjmctl.control.Target`,
and the analytic maxima v_dmax, ω_dmax that the tracking law (38) divides by.

* :class:`StationaryTarget` — a fixed pose (the regulation problem of §basic-law);
* :class:`StraightLine` — the controlled point moves along a straight segment
  with a smooth speed profile (:class:`MinimumJerk` or :class:`Trapezoidal`),
  the orientation held or interpolated by slerp on SO(3).

Velocities are analytic, never finite differences. Before the start time the
target rests at the start pose, after ``start_time + duration`` at the end
pose (exactly the given one).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.control.base import Target
from gjmctl.exceptions import StateError, TrajectoryError, UnknownNameError
from gjmctl.pose import Pose


class ProfileValue(NamedTuple):
    """A normalized speed profile at normalized time u ∈ [0, 1]."""

    progress: float
    """s(u) ∈ [0, 1], the fraction of the path covered [-]."""
    rate: float
    """ds/du, the progress rate per unit normalized time [-]."""


class Profile(ABC):
    """A rest-to-rest speed profile s(u), s(0) = 0, s(1) = 1, ds/du(0) = ds/du(1) = 0."""

    #: Name used in scenario files.
    name: str = ""

    @abstractmethod
    def __call__(self, u: float) -> ProfileValue:
        """s(u) and ds/du at normalized time u ∈ [0, 1]."""

    @property
    @abstractmethod
    def peak_rate(self) -> float:
        """max_u ds/du [-]: the peak speed is peak_rate · L / D."""


class MinimumJerk(Profile):
    """Minimum-jerk profile s = 10u³ − 15u⁴ + 6u⁵ (zero velocity and acceleration at both ends)."""

    name = "minimum_jerk"

    def __call__(self, u: float) -> ProfileValue:
        """s(u) and ds/du = 30u²(1 − u)²."""
        u2 = u * u
        return ProfileValue(u2 * u * (10.0 - 15.0 * u + 6.0 * u2), 30.0 * u2 * (1.0 - u) ** 2)

    @property
    def peak_rate(self) -> float:
        """1.875, reached at u = ½."""
        return 1.875


class Trapezoidal(Profile):
    """Trapezoidal speed: constant acceleration, cruise, constant deceleration.

    Args:
        acceleration_fraction: Fraction f ∈ (0, ½] of the duration spent
            accelerating (and as much decelerating); f = ½ is a triangle.

    Raises:
        TrajectoryError: f is outside (0, ½].
    """

    name = "trapezoidal"

    def __init__(self, acceleration_fraction: float = 0.25) -> None:
        fraction = float(acceleration_fraction)
        if not 0.0 < fraction <= 0.5:
            raise TrajectoryError(
                f"acceleration_fraction must be in (0, 0.5], got {acceleration_fraction!r}"
            )
        self.acceleration_fraction = fraction

    def __call__(self, u: float) -> ProfileValue:
        """s(u) and ds/du, piecewise quadratic / linear / quadratic."""
        f = self.acceleration_fraction
        peak = self.peak_rate
        if u < f:
            return ProfileValue(0.5 * peak * u * u / f, peak * u / f)
        if u <= 1.0 - f:
            return ProfileValue(peak * (u - 0.5 * f), peak)
        rest = 1.0 - u
        return ProfileValue(1.0 - 0.5 * peak * rest * rest / f, peak * rest / f)

    @property
    def peak_rate(self) -> float:
        """1 / (1 − f), the cruise rate."""
        return 1.0 / (1.0 - self.acceleration_fraction)


#: Profiles by scenario-file name.
PROFILES: dict[str, type[Profile]] = {"minimum_jerk": MinimumJerk, "trapezoidal": Trapezoidal}


class Trajectory(ABC):
    """A desired pose and twist of the controlled frame as functions of time."""

    @abstractmethod
    def target(self, t: float) -> Target:
        """The desired pose and twist at time ``t`` [s]."""

    @property
    @abstractmethod
    def max_linear_speed(self) -> float:
        """v_dmax = max_t ‖v_d(t)‖ [m/s] (eq. (38))."""

    @property
    @abstractmethod
    def max_angular_speed(self) -> float:
        """ω_dmax = max_t ‖ω_d(t)‖ [rad/s] (eq. (38))."""

    @property
    @abstractmethod
    def duration(self) -> float:
        """How long the target moves [s] (0 for a stationary one)."""

    @property
    def end_time(self) -> float:
        """The time after which the target no longer moves [s]."""
        return self.duration


class StationaryTarget(Trajectory):
    """A target that never moves (§basic-law).

    Args:
        rotation: A_T, shape (3, 3), a rotation matrix.
        position: p_T, shape (3,) [m].

    Raises:
        TrajectoryError: Not a rotation matrix, or a wrong shape.
    """

    def __init__(self, rotation: np.ndarray, position: np.ndarray) -> None:
        pose = _pose(rotation, position, "target")
        zero = np.zeros(3)
        zero.flags.writeable = False
        self._target = Target(pose.R, pose.p, zero, zero)

    def target(self, t: float) -> Target:
        """The fixed pose, zero twist, at any ``t``."""
        return self._target

    @property
    def max_linear_speed(self) -> float:
        """0 [m/s]."""
        return 0.0

    @property
    def max_angular_speed(self) -> float:
        """0 [rad/s]."""
        return 0.0

    @property
    def duration(self) -> float:
        """0 [s]."""
        return 0.0


class StraightLine(Trajectory):
    """The controlled point moves along a segment; the orientation is held or slerped.

    With progress s(t) = profile((t − t₀)/D):

        p_T(t) = p₀ + s (p₁ − p₀),             v_d(t) = (p₁ − p₀) ṡ,
        A_T(t) = A₀ exp(s φ),  φ = log(A₀ᵀA₁),  ω_d(t) = A₀ φ ṡ

    (ω_d in I; φ is the rotation vector from A₀ to A₁ in A₀'s axes, so the
    rotation axis is fixed and the angle grows like the position).

    Args:
        start_position: p₀ [m], shape (3,).
        end_position: p₁ [m], shape (3,).
        start_rotation: A₀, shape (3, 3).
        end_rotation: A₁; ``None`` holds A₀. The relative rotation should be
            below π (at π the slerp direction is Pinocchio's log3 choice).
        start_time: t₀ [s], when the motion starts.
        duration: D > 0 [s], how long it lasts.
        profile: ``"minimum_jerk"``, ``"trapezoidal"`` or a :class:`Profile`.

    Raises:
        TrajectoryError: A bad shape, rotation, time or duration.
        UnknownNameError: An unknown profile name (the valid ones are listed).
    """

    def __init__(
        self,
        start_position: np.ndarray,
        end_position: np.ndarray,
        start_rotation: np.ndarray,
        end_rotation: np.ndarray | None = None,
        *,
        start_time: float = 0.0,
        duration: float,
        profile: str | Profile = "minimum_jerk",
    ) -> None:
        start = _pose(start_rotation, start_position, "start")
        end = _pose(start.R if end_rotation is None else end_rotation, end_position, "end")
        if not math.isfinite(start_time):
            raise TrajectoryError(f"start_time must be finite [s], got {start_time!r}")
        if not (math.isfinite(duration) and duration > 0.0):
            raise TrajectoryError(f"duration must be a positive finite time [s], got {duration!r}")
        if isinstance(profile, str):
            if profile not in PROFILES:
                raise UnknownNameError("profile", profile, PROFILES)
            profile = PROFILES[profile]()
        self.profile = profile
        """The speed profile s(u)."""
        self.start = start
        """Start pose (A₀, p₀)."""
        self.end = end
        """End pose (A₁, p₁)."""
        self.start_time = float(start_time)
        """t₀ [s]."""
        self._duration = float(duration)
        self._displacement = end.p - start.p
        self._rotation_vector = (
            np.zeros(3) if end_rotation is None else np.asarray(pin.log3(start.R.T @ end.R))
        )
        self._world_axis = start.R @ self._rotation_vector  # A₀ φ
        zero = np.zeros(3)
        zero.flags.writeable = False
        self._at_start = Target(start.R, start.p, zero, zero)
        self._at_end = Target(end.R, end.p, zero, zero)

    @property
    def duration(self) -> float:
        """D [s]."""
        return self._duration

    @property
    def end_time(self) -> float:
        """t₀ + D [s]."""
        return self.start_time + self._duration

    @property
    def length(self) -> float:
        """‖p₁ − p₀‖ [m]."""
        return float(np.linalg.norm(self._displacement))

    @property
    def angle(self) -> float:
        """‖φ‖, the rotation angle from A₀ to A₁ [rad]."""
        return float(np.linalg.norm(self._rotation_vector))

    @property
    def max_linear_speed(self) -> float:
        """peak_rate · L / D [m/s] (1.875 L/D for minimum jerk)."""
        return self.profile.peak_rate * self.length / self._duration

    @property
    def max_angular_speed(self) -> float:
        """peak_rate · ‖φ‖ / D [rad/s]."""
        return self.profile.peak_rate * self.angle / self._duration

    def target(self, t: float) -> Target:
        """The desired pose and twist at ``t`` [s]; the exact end pose after t₀ + D."""
        u = (t - self.start_time) / self._duration
        if u <= 0.0:
            return self._at_start
        if u >= 1.0:
            return self._at_end
        progress, rate = self.profile(u)
        speed = rate / self._duration  # ds/dt [1/s]
        rotation = self.start.R @ pin.exp3(progress * self._rotation_vector)
        return Target(
            rotation=rotation,
            position=self.start.p + progress * self._displacement,
            linear_velocity=speed * self._displacement,
            angular_velocity=speed * self._world_axis,
        )


def _pose(rotation: np.ndarray, position: np.ndarray, which: str) -> Pose:
    try:
        return Pose(np.asarray(rotation, dtype=float), np.asarray(position, dtype=float))
    except (StateError, ValueError, TypeError) as exc:
        raise TrajectoryError(f"{which} pose of the trajectory: {exc}") from exc
