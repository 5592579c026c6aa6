"""What a real digital controller adds to the loop: computation delay and actuator limits.

The ``[digital]`` keys (:class:`~gjmctl.sim.sections.DigitalSpec`, §digital-effects),
each off by default:

* **Delay** ``delay = d`` [periods T, d ≥ 0, whole or not]: the command computed
  from the measurement at kT is applied from kT + dT. With d = m + f (m whole,
  0 ≤ f < 1) the plant holds, over the period [jT, (j+1)T), the command of
  (j−m−1)T on [jT, jT + fT) and that of (j−m)T on [jT + fT, (j+1)T) (a single
  command when f = 0). Before the first command arrives the plant holds what it
  had: zero torque, or, for velocity servos, the joint rates of t = 0. With
  velocity servos the delay acts on the rate commands, each computed at a T1
  instant from the measurement there, in the same way: dT later, i.e. d·T/T1
  servo periods (each rate command, not only the torque law's τ(k), waits dT).
  A cooperative robot that breaks down gets zero torque at once (its commands
  still in the delay are dropped).
* **Actuator limits**: ``torque_limit`` [N·m] clips each applied joint torque
  (torque plant), ``rate_limit`` [rad/s] each applied rate command (velocity
  servos). The record keeps what the controller computed (``torque_command``)
  and what the plant received (``torque_applied`` = clip(delayed command)).
* **Sensors** (noise and encoder quantization, :mod:`gjmctl.sim.sensors`):
  the controllers see corrupted measurements, the plant and the record the
  true state (the recorded μ(k) is the controller's, from its measurement).

The implicit discrete-model plant (7) evaluates the law inside its own step,
at the new state: none of these effects has a meaning there, and a
``[digital]`` key that is on is refused with it.

:func:`check_digital` checks what the keys need of the other sections (when
the scenario is read); :func:`digital_settings` what they need of the model
(per-joint lengths, when it is built). A :class:`DigitalSettings` is a
setup's; each run starts its own :class:`DigitalRun` (fresh delay lines and
noise generators, so the same setup run twice gives the same record bit for
bit).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gjmctl.exceptions import ScenarioError
from gjmctl.sim.sensors import Sensors, SensorSettings

#: Largest computation delay [periods T].
MAX_DELAY = 100.0
#: Most commands a delay line may hold (d·T/T1 with velocity servos).
MAX_DELAYED = 100_000
#: |d·T/T1 − m| below which the servo delay counts as m whole servo periods.
WHOLE_TOLERANCE = 1e-9


_PER_JOINT = ("theta_noise", "theta_dot_noise", "encoder_resolution", "torque_limit", "rate_limit")
_FLOATING = ("base_pose_noise", "base_twist_noise", "object_pose_noise", "object_twist_noise")


def check_digital(where: str, sections: dict[str, Any]) -> None:
    """What the ``[digital]`` keys need of the plant and of ``[coop]`` (module doc).

    Raises:
        ScenarioError: Names the ``[digital]`` key and what it needs.
    """
    spec = sections.get("digital")
    if spec is None:
        return
    plant, cooperative = sections["simulation"].plant, "coop" in sections
    given = [key for key in ("delay", *_PER_JOINT, *_FLOATING) if _on(getattr(spec, key))]
    if plant == "discrete_model" and given:
        raise ScenarioError(
            f"{where}: [digital] {given[0]}: the 'discrete_model' plant evaluates the law "
            "inside its implicit step (7), where a delay, sensor noise or actuator limits "
            "have no meaning; use plant = 'torque' or 'velocity_servo'"
        )
    needs = {"torque_limit": "torque", "rate_limit": "velocity_servo"}
    for key, wanted in needs.items():
        if _on(getattr(spec, key)) and plant != wanted:
            other = "rate_limit" if key == "torque_limit" else "torque_limit"
            raise ScenarioError(
                f"{where}: [digital] {key} limits the joints of the {wanted!r} plant, not of "
                f"plant = {plant!r} (whose joints take {other})"
            )
    for key in _FLOATING:
        if _on(getattr(spec, key)) and key.startswith("base") == cooperative:
            use = key.replace("base", "object") if cooperative else key.replace("object", "base")
            reason = (
                "a [coop] robot's controller measures the object and its own joints, not its base"
                if cooperative
                else "only a [coop] run measures an object"
            )
            raise ScenarioError(f"{where}: [digital] {key}: {reason}; use {use}")
    if spec.delay > MAX_DELAY:
        raise ScenarioError(
            f"{where}: [digital] delay = {spec.delay!r} periods; at most {MAX_DELAY:g}"
        )
    simulation = sections["simulation"]
    if simulation.rate_period is not None and plant == "velocity_servo":
        held = spec.delay * simulation.period / simulation.rate_period
        if held > MAX_DELAYED:
            raise ScenarioError(
                f"{where}: [digital] delay = {spec.delay!r} periods is {held:.3g} servo periods "
                f"T1; at most {MAX_DELAYED}"
            )
    if simulation.dense_samples and not float(spec.delay).is_integer():
        raise ScenarioError(
            f"{where}: [digital] delay = {spec.delay!r}: [simulation] dense_samples needs one "
            "torque a period, a whole number of periods of delay"
        )


def _on(value: Any) -> bool:
    """Whether a ``[digital]`` value turns its effect on (not ``None``, not all zero)."""
    if value is None:
        return False
    return any(x != 0 for x in np.atleast_1d(value))


@dataclass(frozen=True)
class DigitalSettings:
    """A setup's digital effects, resolved against its model (module doc).

    Attributes:
        delay: Computation delay d [periods T].
        torque_limit: Per-joint |τ| limit [N·m] (record order), or ``None``.
        rate_limit: Per-joint |θ̇_d| limit [rad/s] (record order), or ``None``.
        sensors: Noise and quantization of the measurements.
    """

    delay: float = 0.0
    torque_limit: np.ndarray | None = None
    rate_limit: np.ndarray | None = None
    sensors: SensorSettings = field(default_factory=SensorSettings)

    @property
    def ideal(self) -> bool:
        """Whether no effect is on (every key off: the loop of an ideal controller)."""
        limits = (self.torque_limit, self.rate_limit)
        return self.delay == 0.0 and all(x is None for x in limits) and not self.sensors.active

    def meta(self) -> dict[str, Any]:
        """The record's ``meta["digital"]``: every effect as applied (``None``/0 when off)."""
        listed = {
            "torque_limit": self.torque_limit,
            "rate_limit": self.rate_limit,
        }
        return {
            "delay": self.delay,
            **{key: None if value is None else value.tolist() for key, value in listed.items()},
            **self.sensors.meta(),
        }

    def start(self, period: float, rate_period: float | None) -> DigitalRun:
        """A run's delay lines and noise generators, fresh (the same run twice is the same)."""
        return DigitalRun(self, period, rate_period)


#: No digital effect: the loop of an ideal controller.
IDEAL = DigitalSettings()


def digital_settings(
    spec: Any,
    where: str,
    joints: Sequence[int],
    rebuild: Callable[[np.ndarray, np.ndarray], Any] | None,
) -> DigitalSettings:
    """The ``[digital]`` section resolved against the robots' joint counts.

    A per-joint key is one number, one per joint of all robots (record order),
    or, when every robot has the same n joints, n numbers for each of them.

    Args:
        spec: The ``[digital]`` section (``None``: no effect).
        where: The scenario, for messages.
        joints: Each robot's joint count.
        rebuild: A single robot's ``dynamics.state(q, v)`` (the measured
            :class:`~gjmctl.State` from corrupted q, v); ``None`` for a
            cooperative system.

    Raises:
        ScenarioError: A per-joint key has the wrong length (names it and
            the valid lengths).
    """
    if spec is None:
        return IDEAL
    values = {key: _per_joint(getattr(spec, key), key, where, joints) for key in _PER_JOINT}
    sensors = SensorSettings(
        seed=spec.seed,
        theta=values["theta_noise"],
        theta_dot=values["theta_dot_noise"],
        resolution=values["encoder_resolution"],
        pose=_floating(spec, "pose", rebuild is None),
        twist=_floating(spec, "twist", rebuild is None),
        joints=tuple(joints),
        rebuild=rebuild,
    )
    return DigitalSettings(spec.delay, values["torque_limit"], values["rate_limit"], sensors)


def _floating(spec: Any, kind: str, cooperative: bool) -> tuple[float, float] | None:
    """The object's (``[coop]``) or the base's pose or twist noise, ``None`` when off."""
    value = getattr(spec, f"{'object' if cooperative else 'base'}_{kind}_noise")
    return (float(value[0]), float(value[1])) if _on(value) else None


def _per_joint(value: Any, key: str, where: str, joints: Sequence[int]) -> np.ndarray | None:
    """A per-joint key as one value per joint of all robots (record order), or ``None`` if off."""
    if not _on(value):  # limits and resolutions are > 0: only noise can be all zero
        return None
    total = sum(joints)
    entries = np.atleast_1d(np.asarray(value, dtype=float))
    if entries.size == 1:
        return np.full(total, float(entries[0]))
    if entries.size == total:
        return entries.copy()
    same = len(set(joints)) == 1 and len(joints) > 1
    if same and entries.size == joints[0]:
        return np.tile(entries, len(joints))
    valid = f"one number or {total} (one per joint"
    valid += f", robot 0's first) or {joints[0]} (each robot's)" if same else ")"
    raise ScenarioError(f"{where}: [digital] {key} has {entries.size} entries; expected {valid}")


class DelayLine:
    """Commands computed every period P, applied d periods later (module doc).

    Args:
        delay: d [periods P], d ≥ 0.
        before: What the plant holds until the first command arrives.
    """

    def __init__(self, delay: float, before: list[np.ndarray]) -> None:
        whole = math.floor(delay + WHOLE_TOLERANCE)
        fraction = delay - whole
        self.fraction = 0.0 if abs(fraction) < WHOLE_TOLERANCE else fraction
        """f, the part of a period the older command is held first."""
        self._queue: deque[list[np.ndarray]] = deque([before] * (whole + 1))

    def push(self, command: list[np.ndarray]) -> list[tuple[float, list[np.ndarray]]]:
        """Add the command of this instant; the (part of the period, command) the plant holds."""
        queue = self._queue
        queue.append([np.array(c, dtype=float) for c in command])  # a law may reuse its arrays
        early = queue.popleft()
        late = queue[0]
        if self.fraction == 0.0:
            return [(1.0, late)]
        return [(self.fraction, early), (1.0 - self.fraction, late)]


class DigitalRun:
    """One run's digital effects: delay lines, limits and sensors (module doc).

    Args:
        settings: The setup's effects.
        period: T [s].
        rate_period: T1 [s] of velocity servos, ``None`` for torque plants.
    """

    def __init__(self, settings: DigitalSettings, period: float, rate_period: float | None) -> None:
        self.settings = settings
        self.sensors = Sensors(settings.sensors)
        self._delay = settings.delay
        if rate_period is not None:
            self._delay *= period / rate_period  # the rate commands wait dT = d (T/T1) T1
        self._line: DelayLine | None = None
        self._rates: list[np.ndarray] = []

    def sense(self, measurements: list) -> list:
        """What the controllers see of the true measurements (:mod:`gjmctl.sim.sensors`)."""
        if self._line is None:  # the servos' rates until the first command arrives
            self._rates = [np.array(m.theta_dot, dtype=float) for m in measurements]
        return self.sensors.read(measurements)

    def torques(
        self, torques: list[np.ndarray], broken: Any = ()
    ) -> list[tuple[float, list[np.ndarray]]]:
        """The torques the plant holds over this period: delayed, clipped; broken robots' zero.

        Returns:
            (part of the period T, each robot's torque [N·m]) in time order.
        """
        if self._line is None:
            self._line = DelayLine(self._delay, [np.zeros_like(t) for t in torques])
        held = self._line.push(torques)
        return [(part, self._limit(c, self.settings.torque_limit, broken)) for part, c in held]

    def rates(self, rates: list[np.ndarray]) -> list[tuple[float, list[np.ndarray]]]:
        """The rate commands the servos hold over this T1: delayed, clipped (module doc).

        Returns:
            (part of the period T1, each robot's rate command [rad/s]) in time order.
        """
        if self._line is None:
            self._line = DelayLine(self._delay, self._rates)
        held = self._line.push(rates)
        return [(part, self._limit(c, self.settings.rate_limit)) for part, c in held]

    def row(self, measurements: list) -> dict[str, np.ndarray]:
        """The record's ``DIGITAL_CHANNELS`` at kT (none without sensor effects)."""
        if not self.sensors.active:
            return {}
        return {
            "measured_theta": np.concatenate([m.theta for m in measurements]),
            "measured_theta_dot": np.concatenate([m.theta_dot for m in measurements]),
        }

    def _limit(
        self, commands: list[np.ndarray], limit: np.ndarray | None, broken: Any = ()
    ) -> list[np.ndarray]:
        """Each robot's command clipped to ±limit (zero for the broken robots)."""
        if limit is None and not broken:
            return commands
        out, start = [], 0
        for h, command in enumerate(commands):
            stop = start + command.size
            if h in broken:
                command = np.zeros_like(command)
            elif limit is not None:
                command = np.clip(command, -limit[start:stop], limit[start:stop])
            out.append(command)
            start = stop
        return out
