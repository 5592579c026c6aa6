"""One robot's compiled routes: the whole control period, and the servo period alone.

**The whole period.** For one robot under law (18) or (38), the loop's step (the measured
state, the law, μ(k), the record row, the plant to (k+1)T) is a fixed sequence of the
compiled module's pieces. ``gjmctl._native.ControlPeriod`` (native/control_period.cpp) takes
it in one call and writes the row straight into the record's arrays
(:meth:`gjmctl.record.Recorder.table`). The law's arithmetic is ``gjmctl._native.TaskLaw``
(native/task_law.cpp, from :meth:`gjmctl.control.TransposeLaw.kernel_arguments`); the plant
is the held-torque plant's RKMK4 steps or, on velocity servos, the two-rate conversion's
period (40).

**The servo period.** Where the law must run in Python (your own law inside the two-rate
converter), the n = T/T1 rate commands of eq. (40),
θ̇_d(k1) = θ̇(k1−1) − T1 H*⁻¹(k) {c*(k1−1) − τ(k)}, and the servo plant's steps over each T1
(§velocity-servo-plant) are still one compiled call, ``gjmctl._native.ServoPeriod``
(native/servo_period.cpp: the same c* of eq. (3), the same command, the plant's own RKMK4).

Both apply only where they compute what the Python step computes (tests/test_compiled_period.py
and tests/test_servo_period.py compare whole records): the system measures the plant's own
state (not a dispersed plant, §dispersion); the law is (18) or (38) (:func:`kernel_refusal`);
on velocity servos a plain :class:`~gjmctl.control.TwoRateConverter` of eq. (40) (no estimator,
the robot's own model) on the robot's :class:`~gjmctl.servo_plant.VelocityServoPlant`, no
delay, rate limit or sensor effect; on held torques the robot's
:class:`~gjmctl.plant.TorquePlant` with its compiled RK4 loop. A bundled class's subclass
qualifies where it redefines none of the methods the kernel replaces
(:func:`gjmctl.native.redefined`). Anything else takes the Python step, and the record says
why (:mod:`gjmctl.sim.compiled.route`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from gjmctl.control.compiled import kernel_refusal
from gjmctl.control.two_rate import TwoRateConverter, robot_model
from gjmctl.native import compiled, controlled_frame, model_arrays, redefined, step_control
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.servo_plant import VelocityServoPlant
from gjmctl.sim.compiled.route import Declined, PeriodKernel
from gjmctl.sim.divergence import DIVERGED_RATE

if TYPE_CHECKING:
    from gjmctl.dynamics import State


def compiled_period(setup: Any, system_refusal: str | None) -> PeriodKernel | Declined:
    """One robot's whole control period as one ``ControlPeriod`` call, or why not (module doc).

    Args:
        setup: The run's setup (one robot).
        system_refusal: Why the system is not what the kernel stands for, or ``None``
            (:meth:`gjmctl.sim.system.RobotSystem.compiled_period`).
    """
    servos = setup.rate_period is not None
    declined = _servo_refusal(setup) if servos else _torque_refusal(setup)
    declined = declined or system_refusal
    if declined is not None:
        return Declined(declined)
    law = setup.controllers[0]
    law = law.law if setup.rate_period is not None else law
    refusal = kernel_refusal(law)
    if refusal is not None:
        return Declined(refusal)
    robot, model = setup.system.robot, model_arrays(setup.system.robot.model)
    kernel = compiled.ControlPeriod(
        model,
        **controlled_frame(robot.model, robot.frame_id, robot.rows),
        law=compiled.TaskLaw(**law.kernel_arguments()),
        plant=_period_plant(setup, model),
        period=setup.period,
        diverged_rate=DIVERGED_RATE,
    )
    return PeriodKernel(kernel)


def compiled_servo_period(setup: Any, system_refusal: str | None) -> CompiledServoPeriod | Declined:
    """The Python step's servo periods as one ``ServoPeriod`` call each, or why not.

    Args:
        setup: The run's setup (one robot on velocity servos).
        system_refusal: As for :func:`compiled_period`.
    """
    declined = _servo_refusal(setup) or system_refusal
    if declined is not None:
        return Declined(declined)
    return CompiledServoPeriod(setup.controllers[0], setup.plant)


class CompiledServoPeriod:
    """The n = T/T1 rate commands (40) and plant steps of a period in one compiled call.

    Args:
        converter: The robot's two-rate converter (holds τ(k) and H*(k)⁻¹).
        plant: The robot's velocity-servo plant (time constant, RK4 step).
    """

    def __init__(self, converter: TwoRateConverter, plant: VelocityServoPlant) -> None:
        self.converter = converter
        self._period = compiled.ServoPeriod(
            model_arrays(plant.robot.model),
            time_constant=plant.time_constant,
            fast_period=converter.fast_period,
            substeps=converter.substeps,
            control=step_control(plant),  # as plant.advance over each T1
        )

    @property
    def plant_steps(self) -> tuple[int, int, int]:
        """The plant's RK4 steps so far: (accepted, rejected, intervals given up)."""
        return self._period.plant_steps

    def __call__(
        self, state: PlantState, measurement: State
    ) -> tuple[PlantState, np.ndarray, None]:
        """One period from the plant state at kT, as the loop's Python step returns it.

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


def _torque_refusal(setup: Any) -> str | None:
    """Why the held-torque plant is not one ``HeldTorquePeriod`` reproduces."""
    plant = setup.plant
    if getattr(plant, "implicit", False):
        return "the discrete model (7) is implicit: its torque at k depends on θ̇(k)"
    base, changed = redefined(plant, (TorquePlant,))
    if base is None or changed:
        return f"the plant {type(plant).__name__} is not the held-torque TorquePlant"
    if not isinstance(plant.loop, compiled.HeldTorqueRK4):
        return "the plant's RK4 loop is not the compiled one"
    return None


def _servo_refusal(setup: Any) -> str | None:
    """Why the converter and servos are not what ``ServoPeriod`` reproduces (module doc)."""
    converter, plant, digital = setup.controllers[0], setup.plant, setup.digital
    base, changed = redefined(converter, (TwoRateConverter,))
    if base is None or changed:
        return f"the controller {type(converter).__name__} is not the two-rate converter (40)"
    if converter.estimator is not None or converter.model is not robot_model:
        return "the converter has an estimator or a model other than the robot's own (40)"
    base, changed = redefined(plant, (VelocityServoPlant,))
    if base is None or changed:
        return f"the plant {type(plant).__name__} is not the VelocityServoPlant"
    if digital.delay != 0.0 or digital.rate_limit is not None or digital.sensors.active:
        return "digital effects ([digital]) stand between the converter and the servos"
    return None


def _period_plant(setup: Any, model: Any) -> Any:
    """The setup's plant as ``gjmctl._native.ControlPeriod`` drives it.

    The held-torque plant's RKMK4 steps a period (``HeldTorquePeriod``), or the velocity
    servos' n = T/T1 rate commands (40) and steps (``ServoTwoRatePeriod``).

    Args:
        setup: The run's setup.
        model: The robot's ``gjmctl.native.model_arrays``.
    """
    plant = setup.plant
    if setup.rate_period is None:
        return compiled.HeldTorquePeriod(model, duration=setup.period, control=step_control(plant))
    converter = setup.controllers[0]
    return compiled.ServoTwoRatePeriod(
        model,
        time_constant=plant.time_constant,
        fast_period=converter.fast_period,
        substeps=converter.substeps,
        control=step_control(plant),
    )
