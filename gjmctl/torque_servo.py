"""Velocity servos with a torque behind them: drives of a set bandwidth and torque limit.

:class:`TorqueServoPlant` — a velocity-servo plant on the full floating-base dynamics
(docs/theory.md#torque-servo-plant). The rate command c held over each T1 is what the drives
follow, and they are digital: every sample period T_s (several per T1) they read the state
and hold, until the next sample, the torque

    τ = clip(H_θ (g (c − θ̇) − θ̈₀), −τ_max, τ_max),     g = (1 − e^(−T_s/T_s')) / T_s,

on the held-torque plant (:class:`~gjmctl.plant.TorquePlant`, or the cooperative tree's
:class:`~gjmctl.coop.plant.CoopTorquePlant`). Here θ̈ = H_θ⁻¹ τ + θ̈₀ is how the joints
accelerate with everything else free (the base, the object, the other robots): H_θ⁻¹ is the
joint block of M⁻¹ (for one robot H_θ = H*, eq. (3)) and θ̈₀ the joints' acceleration under
no torque (−H*⁻¹ c*). Unclipped, the drives so give θ̈ = g (c − θ̇) at each sample: the
first-order servo of time constant T_s' of :class:`~gjmctl.servo_plant.VelocityServoPlant`,
exactly at the samples while H_θ and θ̈₀ stay as sampled, and closer to it as T_s shrinks.
What the drives add is the torque that motion takes, its limit τ_max, and the sampling.
(A locked robot's joints are counted free in the others' H_θ.)

The plant keeps, for the loop, the drive torque of largest magnitude on each joint over the
control period (``torque_applied``) and the work the drives did, Σ τ_iᵀ (θ(t_{i+1}) − θ(t_i)):
each τ_i is held, so that sum is the change of the kinetic energy (the energy identity).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.exceptions import ModelError, ScenarioError
from gjmctl.plant import PlantState

#: Servo time constant of a torque servo with none given, as a fraction of T1 [-]: the drive
#: settles to 95 % (three time constants) within one rate command.
TIME_CONSTANT_OF_T1 = 1.0 / 3.0
#: Servo samples per servo time constant with no servo period given [-]: T_s = T_s'/4.
SAMPLES_PER_TIME_CONSTANT = 4


class TorqueServoPlant:
    """Joint drives that turn held rate commands into torques on a held-torque plant.

    Args:
        plant: The held-torque plant the drives act on (``advance(state, torque, duration)``),
            its joints in ``v[6:]`` order.
        model: The plant's Pinocchio model (a free flyer, then one angle per joint).
        time_constant: The drives' time constant T_s' [s] (> 0).
        servo_period: The drives' sample period T_s [s] (> 0).
        torque_limit: Each joint's largest torque τ_max [N·m], v[6:] order.
        split: The plant's joint vector as one vector per robot (the record's order).

    Raises:
        ModelError: A joint after the root has more than one coordinate (a continuous joint's
            cos/sin pair): its angle's travel, hence the servos' work, is not one subtraction.
    """

    implicit = False

    def __init__(
        self,
        plant: Any,
        model: pin.Model,
        time_constant: float,
        servo_period: float,
        torque_limit: np.ndarray,
        split: Callable[[np.ndarray], list[np.ndarray]],
    ) -> None:
        if model.nq - 7 != model.nv - 6:
            raise ModelError(
                f"torque servos need one angle per joint; model {model.name!r} has "
                f"{model.nq - 7} joint coordinates for {model.nv - 6} joints"
            )
        self.plant, self.model = plant, model
        self.time_constant, self.servo_period = time_constant, servo_period
        self.torque_limit = np.asarray(torque_limit, dtype=float)
        self.split = split
        self.rate = -math.expm1(-servo_period / time_constant) / servo_period
        """g [1/s] (module doc)."""
        self._data = model.createData()
        self.begin()

    def __getattr__(self, name: str) -> Any:
        """What the held-torque plant has and the drives do not: its model, step rule, locks."""
        if name == "plant":  # not yet set (unpickling)
            raise AttributeError(name)
        return getattr(self.plant, name)

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        """Pickled as its arguments (the held-torque plant rebuilds its own loop)."""
        arguments = (self.plant, self.model, self.time_constant, self.servo_period)
        return type(self), (*arguments, self.torque_limit, self.split)

    def begin(self) -> None:
        """Start a run: the held-torque plant's; the drives off for no joint, no work, no peak."""
        self.plant.begin()
        self.off = np.zeros(self.torque_limit.shape, dtype=bool)
        """Joints whose drive gives no torque (a broken robot's, :meth:`switch_off`)."""
        self.work = 0.0
        """The drives' work since the run began [J]."""
        self._peak = np.zeros(self.torque_limit.shape)

    def switch_off(self, joints: np.ndarray) -> None:
        """From now on the drives of ``joints`` (a mask, v[6:] order) give no torque."""
        self.off = np.asarray(joints, dtype=bool)

    def torque(self, state: PlantState, command: np.ndarray) -> np.ndarray:
        """The drives' torque at ``state`` for the rate ``command`` [N·m] (module doc)."""
        model, data = self.model, self._data
        inverse = inverse_mass_matrix(model, data, state.q)
        unforced = pin.aba(model, data, state.q, state.v, np.zeros(model.nv))[6:]  # θ̈₀
        wanted = self.rate * (command - state.v[6:]) - unforced
        torque = np.linalg.solve(inverse[6:, 6:], wanted)  # H_θ (g (c − θ̇) − θ̈₀)
        torque = np.clip(torque, -self.torque_limit, self.torque_limit)
        torque[self.off] = 0.0
        return torque

    def advance(self, state: PlantState, command: np.ndarray, duration: float) -> PlantState:
        """Integrate over ``duration`` [s] with the rate ``command`` [rad/s] held.

        The interval is cut into the fewest equal servo periods no longer than T_s; each
        holds the drives' torque of its start.
        """
        samples = max(1, math.ceil(duration / self.servo_period * (1.0 - 1e-12)))
        command = np.asarray(command, dtype=float)
        for _ in range(samples):
            torque = self.torque(state, command)
            following = self.plant.advance(state, torque, duration / samples)
            self.work += float(torque @ (following.q[7:] - state.q[7:]))  # held: τᵀ Δθ
            bigger = np.abs(torque) > np.abs(self._peak)
            self._peak[bigger] = torque[bigger]
            state = following
        return state

    def period_torques(self) -> list[np.ndarray]:
        """The largest-magnitude servo torque of each joint since the last call, per robot."""
        peak, self._peak = self._peak, np.zeros(self.torque_limit.shape)
        return self.split(peak)


def torque_servos(
    plant: Any,
    model: pin.Model,
    settings: Any,
    efforts: list[np.ndarray],
    stack: Callable[[list[np.ndarray]], np.ndarray],
    split: Callable[[np.ndarray], list[np.ndarray]],
) -> TorqueServoPlant:
    """The drives of a ``[simulation] servo = "torque"`` run on the held-torque ``plant``.

    Args:
        plant: The held-torque plant (one robot's, or the cooperative tree's).
        model: Its Pinocchio model.
        settings: The ``[simulation]`` section: ``rate_period`` T1, ``servo_time_constant``
            (0: T1/3), ``servo_sample_period`` (``None``: a quarter of the time constant),
            ``servo_torque_limit`` (``None``: the URDF's; a number, or one per joint).
        efforts: Each robot's URDF effort limits [N·m], its θ order (Pinocchio's
            ``effortLimit``; the largest float where the URDF gives none).
        stack: Per-robot vectors as the plant's joint vector.
        split: The plant's joint vector as per-robot vectors.

    Raises:
        ScenarioError: The torque limits are not one per joint, or the sample period is
            longer than T1.
    """
    rate_period = settings.rate_period
    constant = settings.servo_time_constant or TIME_CONSTANT_OF_T1 * rate_period
    sample = settings.servo_sample_period or constant / SAMPLES_PER_TIME_CONSTANT
    if sample > rate_period:
        raise ScenarioError(
            f"[simulation] servo_sample_period = {sample:g} s is longer than rate_period = "
            f"{rate_period:g} s: a drive samples at least once per rate command"
        )
    limit = settings.servo_torque_limit
    if limit is None:
        limits = [np.asarray(effort, dtype=float) for effort in efforts]
    elif np.ndim(limit) == 0:
        limits = [np.full(np.shape(effort), float(limit)) for effort in efforts]
    elif all(len(limit) == len(effort) for effort in efforts):
        limits = [np.asarray(limit, dtype=float) for _ in efforts]
    else:
        joints = sorted({len(effort) for effort in efforts})
        raise ScenarioError(
            f"[simulation] servo_torque_limit: give one number or one per joint "
            f"({' or '.join(map(str, joints))}), got {len(limit)}"
        )
    return TorqueServoPlant(plant, model, constant, sample, stack(limits), split)


def one_robot(joint_vector: np.ndarray) -> list[np.ndarray]:
    """A single robot's joint vector as the per-robot list (:attr:`TorqueServoPlant.split`)."""
    return [joint_vector]
