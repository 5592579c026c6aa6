"""The loop's control step as one compiled call, where a setup allows it.

For one robot under a bundled transpose-type law (18) or (38), the loop's
step (:func:`gjmctl.sim.loop._stepper`: the measured state, the law, μ(k),
the record row, the plant to (k+1)T) is a fixed sequence of the compiled
module's own pieces with Python bookkeeping between them.
``gjmctl._native.ControlPeriod`` (native/control_period.cpp) takes the whole
sequence in one call and writes the row straight into the record's arrays
(:meth:`gjmctl.record.Recorder.table`). The law's arithmetic is
``gjmctl._native.TaskLaw`` (native/task_law.cpp), given by
:meth:`gjmctl.control.TransposeLaw.kernel_arguments`; the plant is the
held-torque plant's RKMK4 steps or, on velocity servos, the two-rate
conversion's period (40) (native/servo_period.cpp).

It applies only where it computes exactly what the Python step computes
(tests/test_compiled_period.py compares whole records): a
:class:`~gjmctl.sim.system.RobotSystem`; a :class:`~gjmctl.control.TransposeLaw`
or :class:`~gjmctl.control.TrackingLaw` itself (not a subclass, which may
change the law), on velocity servos inside a plain
:class:`~gjmctl.control.TwoRateConverter`; a :class:`~gjmctl.plant.TorquePlant`
or :class:`~gjmctl.plant.VelocityServoPlant` on the same robot; no dense output
and no digital effect. Anything else takes the Python step.

Cooperative runs have their own compiled period (:mod:`gjmctl.sim.coop_period`);
:func:`compiled_stepper` and :func:`applies` answer for both.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gjmctl.control.compiled import COMPILED_LAWS
from gjmctl.control.transpose import TransposeLaw
from gjmctl.native import compiled, controlled_frame, model_arrays
from gjmctl.plant import TorquePlant, rk4_steps
from gjmctl.record import Recorder
from gjmctl.sim.coop_period import compiled_coop_stepper, coop_period_applies
from gjmctl.sim.divergence import DIVERGED_RATE
from gjmctl.sim.kernel_step import kernel_stepper
from gjmctl.sim.servo_period import servo_period_applies
from gjmctl.sim.system import RobotSystem


def compiled_law(setup: Any) -> TransposeLaw | None:
    """The law the compiled period computes for ``setup``, ``None`` where it computes none.

    On a torque plant the controller itself; on velocity servos the law inside the plain
    :class:`~gjmctl.control.TwoRateConverter` of eq. (40) on the robot's own servo plant,
    where the compiled servo period applies
    (:func:`~gjmctl.sim.servo_period.servo_period_applies`).
    """
    if compiled is None or type(setup.system) is not RobotSystem or len(setup.controllers) != 1:
        return None
    law = setup.controllers[0]
    if setup.rate_period is not None:
        if not servo_period_applies(setup):
            return None
        law = law.law
    return law if type(law) in COMPILED_LAWS else None


def plant_applies(setup: Any) -> bool:
    """Whether ``setup``'s plant runs in the compiled period (module doc).

    The robot's own model (no dispersed plant), no dense output, no digital effect;
    the held-torque plant with the compiled RK4 loop, or velocity servos (whose plant
    :func:`compiled_law` has checked).
    """
    plant = setup.plant
    if plant.robot is not setup.system.robot or setup.dense_samples or not setup.digital.ideal:
        return False
    if setup.rate_period is not None:
        return True
    return type(plant) is TorquePlant and isinstance(plant._loop, compiled.HeldTorqueRK4)


def period_plant(setup: Any, model: Any) -> Any:
    """The setup's plant as ``gjmctl._native.ControlPeriod`` drives it (:func:`plant_applies`).

    The held-torque plant's RKMK4 steps a period (``HeldTorquePeriod``), or the velocity
    servos' n = T/T1 rate commands (40) and steps (``ServoTwoRatePeriod``).

    Args:
        setup: The run's setup.
        model: The robot's ``gjmctl.native.model_arrays``.
    """
    plant = setup.plant
    if setup.rate_period is None:
        steps = rk4_steps(setup.period, plant.max_step)
        return compiled.HeldTorquePeriod(model, step=setup.period / steps, steps=steps)
    converter = setup.controllers[0]
    return compiled.ServoTwoRatePeriod(
        model,
        time_constant=plant.time_constant,
        fast_period=converter.fast_period,
        substeps=converter.substeps,
        steps=rk4_steps(converter.fast_period, plant.max_step),
    )


def applies(setup: Any) -> bool:
    """Whether ``setup`` runs on a compiled period: one robot's or the cooperative one."""
    if compiled_law(setup) is not None and plant_applies(setup):
        return True
    return coop_period_applies(setup)


def compiled_stepper(
    setup: Any, recorder: Recorder, steps: int
) -> Callable[[int], str | None] | None:
    """The loop's step k as one compiled call, or ``None`` where it does not apply.

    Args:
        setup: The run's :class:`~gjmctl.sim.loop.Setup`.
        recorder: The run's recorder, with room for ``steps + 1`` rows.
        steps: The run's number of periods.

    Returns:
        ``step_once(k)``: writes row k, advances the plant to (k+1)T unless
        k = ``steps``, and returns why the run diverged, or ``None``.
    """
    law = compiled_law(setup)
    if law is None or not plant_applies(setup):
        return compiled_coop_stepper(setup, recorder, steps)
    robot, period = setup.system.robot, setup.period
    model = model_arrays(robot.model)
    kernel = compiled.ControlPeriod(
        model,
        **controlled_frame(robot.model, robot.frame_id, robot.rows),
        law=compiled.TaskLaw(**law.kernel_arguments()),
        plant=period_plant(setup, model),
        period=period,
        diverged_rate=DIVERGED_RATE,
    )
    return kernel_stepper(kernel, setup, recorder, steps)
