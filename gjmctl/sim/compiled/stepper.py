"""A compiled control period as the loop's step (:mod:`gjmctl.sim.compiled`).

The compiled periods (``gjmctl._native.ControlPeriod`` for one robot,
``CoopPeriod`` for the cooperative robots) take the whole step k in one call:
they write row k straight into the recorder's table
(:meth:`gjmctl.record.Recorder.table`), advance the plant unless k is the last
instant, and return a status, which :func:`kernel_stepper` turns into the cause
the loop's Python step would give (:mod:`gjmctl.sim.divergence`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gjmctl.record import Recorder
from gjmctl.sim.divergence import NON_FINITE, too_fast


def kernel_stepper(
    kernel: Any,
    setup: Any,
    recorder: Recorder,
    steps: int,
    conditions: Callable[[float], tuple] | None = None,
) -> Callable[[int], str | None]:
    """The loop's step k on a compiled period, from the setup's initial state.

    Args:
        kernel: The compiled period (``columns``, ``width``, ``set_state``, ``step``).
        setup: The run's :class:`~gjmctl.sim.loop.Setup`.
        recorder: The run's recorder, with room for ``steps + 1`` rows.
        steps: The run's number of periods.
        conditions: The step's arguments after the target at time t [s] (the
            cooperative period's broken robots); ``None``: none.

    Returns:
        ``step_once(k)``: writes row k, advances the plant to (k+1)T unless
        k = ``steps``, and returns why the run diverged, or ``None``.
    """
    kernel.set_state(setup.initial.q, setup.initial.v)
    columns = kernel.columns
    table = recorder.table(columns, kernel.width)
    margin = next(offset for name, offset, _ in columns if name == "damping_margin")
    target_at, step_of, period = setup.trajectory.target, kernel.step, setup.period
    conditions = conditions or _none

    def step_once(step: int) -> str | None:
        t = step * period
        status = step_of(table[step], t, *target_at(t), *conditions(t), step < steps)
        recorder.wrote(step + 1)
        if status == 0:  # running
            return None
        return NON_FINITE if status == 1 else too_fast(table[: step + 1, margin])

    return step_once


def _none(t: float) -> tuple:
    """No step arguments after the target."""
    return ()
