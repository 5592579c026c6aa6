"""Sensor noise and encoder quantization: what the controllers see of the true state.

At every instant the controllers measure (each kT, and each T1 instant with
velocity servos), every measurement gets, from the ``[digital]`` keys
(§digital-effects):

* joint angles θ + σ_θ z, then rounded to the nearest whole multiple of the
  encoder resolution r: ``r · round((θ + σ_θ z) / r)``;
* joint rates θ̇ + σ_θ̇ z;
* the base pose (a single robot) or the object pose (each robot of a
  ``[coop]`` run measures it with its own sensor, independently of the
  others): position p + σ_p z, orientation R exp([σ_R z]×) (a rotation vector
  in the body's own frame);
* the base twist (its own frame, as in the plant's v) or the object twist
  (world axes): linear + σ_v z, angular + σ_ω z,

z independent standard normal samples (white noise, a new sample at every
measurement). A single robot's measurement is then rebuilt as a
:class:`~gjmctl.State` from the corrupted q, v, so J*, H*, c* and the frame
pose are those of the corrupted θ and base pose; a cooperative robot's
:class:`~gjmctl.coop.control.RobotMeasurement` holds the corrupted object
pose and twist and its corrupted joints, from which its law computes Jʰ.

Each quantity draws from its own generator, spawned from the one ``seed``
(:class:`numpy.random.SeedSequence`), so turning one noise on or off leaves
the samples of the others unchanged, and a run is reproducible bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

#: One generator each: θ, θ̇, position, orientation, linear and angular velocity.
_STREAMS = 6


@dataclass(frozen=True)
class SensorSettings:
    """The measurement corruption of a setup (module doc).

    Attributes:
        seed: Seed of the noise generators.
        theta: σ of θ per joint [rad] (record order), or ``None``.
        theta_dot: σ of θ̇ per joint [rad/s], or ``None``.
        resolution: Encoder step per joint [rad], or ``None``.
        pose: (σ position [m], σ orientation [rad]) of the base or object, or ``None``.
        twist: (σ linear [m/s], σ angular [rad/s]) of the base or object, or ``None``.
        joints: Number of joints of each robot.
        rebuild: A single robot's ``dynamics.state(q, v)``; ``None`` for a
            cooperative system (whose measurements are RobotMeasurements).
    """

    seed: int = 0
    theta: np.ndarray | None = None
    theta_dot: np.ndarray | None = None
    resolution: np.ndarray | None = None
    pose: tuple[float, float] | None = None
    twist: tuple[float, float] | None = None
    joints: tuple[int, ...] = ()
    rebuild: Callable[[np.ndarray, np.ndarray], Any] | None = None

    @property
    def active(self) -> bool:
        """Whether any measurement is corrupted."""
        effects = (self.theta, self.theta_dot, self.resolution, self.pose, self.twist)
        return any(effect is not None for effect in effects)

    def meta(self) -> dict[str, Any]:
        """The sensor entries of the record's ``meta["digital"]`` (``None`` when off)."""
        floating, other = ("object", "base") if self.rebuild is None else ("base", "object")

        def listed(value: Any) -> list[float] | None:
            return None if value is None else [float(x) for x in value]

        return {
            "seed": self.seed,
            "theta_noise": listed(self.theta),
            "theta_dot_noise": listed(self.theta_dot),
            "encoder_resolution": listed(self.resolution),
            f"{floating}_pose_noise": listed(self.pose),
            f"{floating}_twist_noise": listed(self.twist),
            f"{other}_pose_noise": None,
            f"{other}_twist_noise": None,
        }


class Sensors:
    """One run's sensors: fresh generators from the seed (module doc).

    Args:
        settings: What is corrupted, and how much.
    """

    def __init__(self, settings: SensorSettings) -> None:
        self.settings = settings
        self.active = settings.active
        """Whether :meth:`read` changes anything."""
        seeds = np.random.SeedSequence(settings.seed).spawn(_STREAMS)
        self._streams = [np.random.default_rng(seed) for seed in seeds]

    def read(self, measurements: list) -> list:
        """The corrupted measurements, robot by robot (unchanged when nothing is on)."""
        if not self.active:
            return measurements
        s = self.settings
        count = len(measurements)
        theta = np.concatenate([m.theta for m in measurements])
        theta_dot = np.concatenate([m.theta_dot for m in measurements])
        streams = self._streams
        if s.theta is not None:
            theta = theta + s.theta * streams[0].standard_normal(theta.size)
        if s.resolution is not None:
            theta = s.resolution * np.round(theta / s.resolution)
        if s.theta_dot is not None:
            theta_dot = theta_dot + s.theta_dot * streams[1].standard_normal(theta_dot.size)
        pose = twist = None
        if s.pose is not None:
            shifts = s.pose[0] * streams[2].standard_normal((count, 3))
            turns = s.pose[1] * streams[3].standard_normal((count, 3))
            pose = list(zip(shifts, turns, strict=True))
        if s.twist is not None:
            linear = s.twist[0] * streams[4].standard_normal((count, 3))
            angular = s.twist[1] * streams[5].standard_normal((count, 3))
            twist = np.concatenate([linear, angular], axis=1)
        ends = np.cumsum(s.joints)
        thetas, rates = np.split(theta, ends[:-1]), np.split(theta_dot, ends[:-1])
        return [
            self._one(m, thetas[h], rates[h], None if pose is None else pose[h], twist, h)
            for h, m in enumerate(measurements)
        ]

    def _one(
        self,
        measurement: Any,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        pose: tuple[np.ndarray, np.ndarray] | None,
        twist: np.ndarray | None,
        h: int,
    ) -> Any:
        """One robot's corrupted measurement: a rebuilt State or a RobotMeasurement."""
        rebuild = self.settings.rebuild
        if rebuild is None:  # a cooperative robot: the object and its own joints
            placement, velocity = measurement.object_pose, measurement.object_twist
            if pose is not None:
                placement = _moved(placement, *pose)
            if twist is not None:
                velocity = velocity + twist[h]
            return measurement._replace(
                object_pose=placement, object_twist=velocity, theta=theta, theta_dot=theta_dot
            )
        q, v = np.array(measurement.q), np.array(measurement.v)
        q[7:], v[6:] = theta, theta_dot
        if pose is not None:
            q[:7] = pin.SE3ToXYZQUAT(_moved(pin.XYZQUATToSE3(q[:7]), *pose))
        if twist is not None:
            v[:6] += twist[h]
        return rebuild(q, v)


def _moved(placement: pin.SE3, shift: np.ndarray, turn: np.ndarray) -> pin.SE3:
    """A placement with its position shifted [m] and turned by a body-frame rotation vector."""
    return pin.SE3(placement.rotation @ pin.exp3(turn), placement.translation + shift)
