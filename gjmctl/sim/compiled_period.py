"""The loop's control step as one compiled call, where a setup allows it.

For one robot under a bundled transpose-type law (18) or (38) on the
held-torque plant, the loop's step (:func:`gjmctl.sim.loop._stepper`: the
measured state, the law, μ(k), the record row, the plant's RKMK4 steps to
(k+1)T) is a fixed sequence of the compiled module's own pieces with Python
bookkeeping between them. ``gjmctl._native.ControlPeriod``
(native/control_period.cpp) takes the whole sequence in one call and writes
the row straight into the record's arrays (:meth:`gjmctl.record.Recorder.table`);
the law's arithmetic is ``gjmctl._native.TaskLaw`` (native/task_law.cpp),
given by :meth:`gjmctl.control.TransposeLaw.kernel_arguments`.

It applies only where it computes exactly what the Python step computes
(tests/test_compiled_period.py compares whole records): a
:class:`~gjmctl.sim.system.RobotSystem`, a :class:`~gjmctl.control.TransposeLaw`
or :class:`~gjmctl.control.TrackingLaw` itself (not a subclass, which may
change the law), a :class:`~gjmctl.plant.TorquePlant` on the same robot with
the compiled RK4 loop, no velocity servos, no dense output and no digital
effects. Anything else takes the Python step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gjmctl.control.tracking import TrackingLaw
from gjmctl.control.transpose import TransposeLaw
from gjmctl.native import compiled, model_arrays
from gjmctl.plant import TorquePlant, rk4_steps
from gjmctl.record import Recorder
from gjmctl.sim.divergence import DIVERGED_RATE, NON_FINITE, too_fast
from gjmctl.sim.system import RobotSystem

#: The laws the compiled period computes (exactly these classes).
COMPILED_LAWS = (TransposeLaw, TrackingLaw)


def applies(setup: Any) -> bool:
    """Whether ``setup`` runs on the compiled period (module doc)."""
    plant = setup.plant
    return (
        compiled is not None
        and type(setup.system) is RobotSystem
        and len(setup.controllers) == 1
        and type(setup.controllers[0]) in COMPILED_LAWS
        and type(plant) is TorquePlant
        and plant.robot is setup.system.robot
        and isinstance(plant._loop, compiled.HeldTorqueRK4)
        and setup.rate_period is None
        and not setup.dense_samples
        and setup.digital.ideal
    )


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
    if not applies(setup):
        return None
    robot, period = setup.system.robot, setup.period
    frame = robot.model.frames[robot.frame_id]
    arrays = model_arrays(robot.model)
    substeps = rk4_steps(period, setup.plant.max_step)
    kernel = compiled.ControlPeriod(
        **arrays,
        frame_joint=frame.parentJoint,
        frame_placement=frame.placement.homogeneous,
        rows=list(robot.rows),
        law=compiled.TaskLaw(**setup.controllers[0].kernel_arguments()),
        plant=compiled.HeldTorquePeriod(**arrays, step=period / substeps, steps=substeps),
        period=period,
        diverged_rate=DIVERGED_RATE,
    )
    kernel.set_state(setup.initial.q, setup.initial.v)
    columns = kernel.columns
    table = recorder.table(columns, kernel.width)
    margin = next(offset for name, offset, _ in columns if name == "damping_margin")
    target_at, step_of = setup.trajectory.target, kernel.step

    def step_once(step: int) -> str | None:
        t = step * period
        rotation, position, linear, angular = target_at(t)
        status = step_of(table[step], t, rotation, position, linear, angular, step < steps)
        recorder.wrote(step + 1)
        if status == 0:  # running
            return None
        return NON_FINITE if status == 1 else too_fast(float(table[step, margin]))

    return step_once
