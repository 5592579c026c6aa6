"""A single robot's control period on velocity servos, compiled (§two-rate).

Inside a period [kT, (k+1)T) of a velocity-servo run the law has given τ(k),
and the converter holds it with H*(k)⁻¹. At each of the n = T/T1 servo
instants the rate command of eq. (40),
θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k) {c*(k1−1) − τ(k)}, is held by the servos
over T1 while the plant moves (§velocity-servo-plant). The loop's Python
route (:func:`gjmctl.sim.loop.run`) does this with
:meth:`~gjmctl.control.TwoRateConverter.rate_command` and
:meth:`~gjmctl.plant.VelocityServoPlant.advance` at each T1 — a whole
dynamics pass for c* and a plant call each time — and stays the reference.
:class:`CompiledServoPeriod` does the n steps in one call of the compiled
``gjmctl._native.ServoPeriod`` (native/servo_period.cpp: the same c* of
eq. (3), the same rate command, the plant's own RKMK4 steps).

:func:`compiled_servo_period` chooses it where it computes what the Python
route computes, which is where nothing stands between the converter and the
servos, or between the plant and the measurement:

* ``gjmctl._native`` is built;
* one robot (a :class:`~gjmctl.sim.system.RobotSystem` that measures the
  plant's state on its own model), whose plant is that robot's
  :class:`~gjmctl.plant.VelocityServoPlant` — not a dispersed plant
  (§dispersion), whose c* would be the controller's model and whose steps the
  plant's: the compiled period shares one model's CRBA between them;
* its controller is a :class:`~gjmctl.control.TwoRateConverter` of eq. (40)
  itself: no disturbance estimator (the cooperative converters' observers
  (50) update at every T1) and the one-robot model of eq. (40);
* no ``[digital]`` effect (:mod:`gjmctl.sim.digital`): no delay, no rate
  limit, no sensor noise or quantization.

Elsewhere it returns ``None`` and the loop runs the Python route.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from gjmctl.control.two_rate import TwoRateConverter, robot_model
from gjmctl.native import compiled, model_arrays
from gjmctl.plant import PlantState, VelocityServoPlant, rk4_steps
from gjmctl.sim.system import RobotSystem

if TYPE_CHECKING:
    from gjmctl.dynamics import State

#: The compiled servo period (gjmctl._native), or ``None`` when it is not built.
ServoPeriod = None if compiled is None else compiled.ServoPeriod


class CompiledServoPeriod:
    """The n = T/T1 rate commands (40) and plant steps of a period in one compiled call.

    Args:
        converter: The robot's two-rate converter (holds τ(k) and H*(k)⁻¹).
        plant: The robot's velocity-servo plant (time constant, RK4 step).
    """

    def __init__(self, converter: TwoRateConverter, plant: VelocityServoPlant) -> None:
        self.converter = converter
        steps = rk4_steps(converter.fast_period, plant.max_step)  # as plant.advance over T1
        self._period = ServoPeriod(
            model_arrays(plant.robot.model),
            time_constant=plant.time_constant,
            fast_period=converter.fast_period,
            substeps=converter.substeps,
            steps=steps,
        )

    def __call__(
        self, state: PlantState, measurement: State
    ) -> tuple[PlantState, np.ndarray, None]:
        """One period from the plant state at kT, as the loop's Python route returns it.

        Args:
            state: The plant state at kT.
            measurement: The state the law measured at kT (its c* is the first T1's).

        Returns:
            The plant state at (k+1)T, the period's first rate command [rad/s]
            and ``None`` (no observer estimates).
        """
        converter = self.converter
        q, v, rate = self._period.advance(
            state.q, state.v, measurement.reduced_bias, converter.torque, converter.held_inverse
        )
        return PlantState(q, v), rate, None


def servo_period_applies(setup: Any) -> bool:
    """Whether the compiled servo period computes ``setup``'s servo periods (module doc).

    Args:
        setup: A :class:`gjmctl.sim.loop.Setup` (which imports this module: not named here).
    """
    system, plant, controllers = setup.system, setup.plant, setup.controllers
    if ServoPeriod is None or setup.rate_period is None or len(controllers) != 1:
        return False
    converter = controllers[0]
    digital = setup.digital
    return (
        isinstance(system, RobotSystem)
        and type(system).measure is RobotSystem.measure
        and type(system).measurements is RobotSystem.measurements
        and type(plant) is VelocityServoPlant
        and plant.robot is system.robot
        and type(converter) is TwoRateConverter
        and converter.estimator is None
        and converter.model is robot_model
        and digital.delay == 0.0
        and digital.rate_limit is None
        and not digital.sensors.active
    )


def compiled_servo_period(setup: Any) -> CompiledServoPeriod | None:
    """The compiled servo period of ``setup`` where it applies (:func:`servo_period_applies`)."""
    chosen = servo_period_applies(setup)
    return CompiledServoPeriod(setup.controllers[0], setup.plant) if chosen else None
