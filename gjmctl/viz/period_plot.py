"""The joint rates inside control periods (Fig. 8(b)): what one sample per period hides.

Under a torque held over [kT, (k+1)T) the joint rates change inside the period;
rates converted from that torque once per period and held by velocity servos
(T1 = T) are constant over it, while the two-rate conversion (40) at T1 = T/n
follows the change in n steps (docs/theory.md#two-rate).

Read from run records only: a single-robot run on the held-torque plant made
with ``[simulation] dense_samples = N`` records θ̇ at N instants inside every
period (channels ``dense_time``, ``dense_theta_dot``: the plant's own RK4
steps, sampled by cubic Hermite interpolation, :mod:`gjmctl.dense`).
:func:`rates_inside_periods` reads them for consecutive periods;
:func:`plot_rates_inside_periods` draws them with the rates that velocity-servo
runs of the same experiment held. The figure of the docs
(``docs/img/rates_inside_periods.png``) is::

    held = gjmctl.run_scenario("planar_tracking", simulation__dense_samples=20)
    servos = [gjmctl.run_scenario(name) for name in
              ("planar_tracking_velocity_once", "planar_tracking_velocity")]
    plot_rates_inside_periods(held, 806, servo_runs=servos, labels=["T1 = T", "T1 = T/10"])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from gjmctl.exceptions import GjmctlError, RunRecordError
from gjmctl.record import RunRecord
from gjmctl.viz.recorded_models import require_channels, run_label

#: The channels read (of those ``[simulation] dense_samples = N`` adds, gjmctl.dense).
INSIDE_CHANNELS = ("dense_time", "dense_theta_dot")

#: How to make a record that has them, for the error that says it lacks them.
HOW_TO_RECORD = (
    "record the held-torque run with [simulation] dense_samples = N, e.g. "
    "gjmctl.run_scenario('planar_tracking', simulation__dense_samples=20)"
)


class PeriodRates(NamedTuple):
    """θ̇ sampled inside consecutive control periods of a held-torque run."""

    times: np.ndarray
    """Sampling instants kT + jT/N, shape (periods × N,) [s]."""
    theta_dot: np.ndarray
    """θ̇ at those instants, shape (periods × N, n) [rad/s]."""


def require_inside_channels(run: RunRecord) -> None:
    """Raise a one-line error naming the run to make if the record has no samples inside T.

    Args:
        run: The record that should hold the held-torque run's dense samples.

    Raises:
        RunRecordError: The record lacks ``dense_time`` or ``dense_theta_dot``
            (a run without ``dense_samples``, or not a single-robot
            held-torque run); the message says how to record one.
    """
    missing = [name for name in INSIDE_CHANNELS if name not in run.channels]
    if missing:
        where = str(run.path) if run.path is not None else f"run {run_label(run)!r}"
        plant = run.meta.get("plant")
        raise RunRecordError(
            f"{where} (plant {plant!r}) has no rates inside its periods (lacks {missing}): "
            f"{HOW_TO_RECORD}"
        )


def rates_inside_periods(run: RunRecord, first: int, periods: int) -> PeriodRates:
    """θ̇ recorded inside periods ``first`` … ``first + periods − 1`` of a held-torque run.

    Args:
        run: A single-robot held-torque run recorded with ``[simulation]
            dense_samples = N`` (its channels ``dense_time``, ``dense_theta_dot``).
        first: Index k of the first period (its start is kT).
        periods: How many consecutive periods.

    Raises:
        RunRecordError: The record has no samples inside its periods (the
            message says which run to make and how).
        GjmctlError: The periods are not in the run.
    """
    require_inside_channels(run)
    if not (0 <= first and periods >= 1 and first + periods < run.steps):
        raise GjmctlError(
            f"{run_label(run)}: periods {first}..{first + periods - 1} are not all in the run "
            f"(it has {run.steps - 1} periods)"
        )
    rows = slice(first, first + periods)  # the last row, which no period follows, is NaN
    times = np.asarray(run["dense_time"][rows], dtype=float)
    rates = np.asarray(run["dense_theta_dot"][rows], dtype=float)
    return PeriodRates(times.reshape(-1), rates.reshape(times.size, rates.shape[-1]))


def plot_rates_inside_periods(
    run: RunRecord,
    first: int,
    periods: int = 3,
    joint: int = 0,
    servo_runs: Sequence[RunRecord] = (),
    labels: Sequence[str] = (),
) -> Figure:
    """θ̇ of one joint inside periods of a held-torque run, and servo runs' held rates.

    Draws the held-torque run's recorded rate inside each period (its dense
    samples, closed by the state at the end of the last period), its samples
    at kT, and for each velocity-servo run the first rate
    command of each period (``rate_command``), held over T1 (a step of T1 = T
    when T1 = T).

    Args:
        run: The held-torque run, recorded with dense samples (see
            :func:`rates_inside_periods`).
        first: Index of the first period drawn.
        periods: Number of periods drawn.
        joint: Index of the joint drawn.
        servo_runs: Velocity-servo runs of the same experiment.
        labels: Their legend labels (default: their scenario names).

    Raises:
        RunRecordError: ``run`` has no samples inside its periods, or a record
            lacks ``time``, ``theta_dot`` (the held-torque run) or
            ``rate_command`` (a servo run).
        GjmctlError: The periods are not in the run.
    """
    inside = rates_inside_periods(run, first, periods)
    require_channels(run, ("time", "theta_dot"))
    for servo in servo_runs:
        require_channels(servo, ("time", "rate_command"))
    figure, axes = plt.subplots(figsize=(7.0, 3.6), layout="constrained")
    steps = slice(first, first + periods + 1)
    end = first + periods  # the last period ends at the next control instant's state
    times = np.append(inside.times, run["time"][end])
    rates = np.append(inside.theta_dot[:, joint], run["theta_dot"][end, joint])
    axes.plot(times, rates, "k-", label=f"{run_label(run)} (held τ)")
    axes.plot(run["time"][steps], run["theta_dot"][steps, joint], "ko", label="samples at kT")
    names = list(labels) or [run_label(servo) for servo in servo_runs]
    for index, (servo, name) in enumerate(zip(servo_runs, names, strict=True)):
        rate_period = servo.meta.get("rate_period") or servo.meta["period"]
        label = f"{name}: first rate command of a period, held T1 = {rate_period * 1e3:g} ms"
        for k in range(first, first + periods):
            start, rate = servo["time"][k], servo["rate_command"][k, joint]
            axes.plot(
                [start, start + rate_period],
                [rate, rate],
                color=f"C{index}",
                lw=2,
                label=label if k == first else None,
            )
    axes.set_xlabel("time t [s]")
    axes.set_ylabel(f"θ̇ of joint {joint + 1} [rad/s]")
    axes.set_title("Joint rate inside the control periods")
    axes.legend(fontsize="small")
    return figure


def plot_torque_and_rate(
    run: RunRecord, start: float = 4.0, end: float = 4.1, joint: int = 1
) -> Figure:
    """One joint's held torque and its rate inside the periods of [start, end] (Fig. 8(b)).

    The paper draws joint 2 of the tracking run over 4.0–4.1 s: the input torque,
    constant over each period T, and the angular velocity it drives, which
    changes inside every period. Both are read from the record: the applied
    torque of each period (``torque_applied``, the command where the plant
    recorded none) and θ̇ at the dense samples inside the periods.

    Args:
        run: A single-robot held-torque run recorded with ``[simulation]
            dense_samples = N`` (see :func:`rates_inside_periods`).
        start: Start of the window [s], rounded down to a control instant.
        end: End of the window [s], rounded up to a control instant.
        joint: Index of the joint drawn (1: the paper's joint 2).

    Raises:
        RunRecordError: The record has no samples inside its periods, or lacks
            ``time``, ``theta_dot`` or ``torque_command``.
        GjmctlError: The window is empty or not in the run.
    """
    require_channels(run, ("time", "theta_dot", "torque_command"))
    times = np.asarray(run["time"], dtype=float)
    first = int(np.searchsorted(times, start + 1e-9, "right")) - 1
    last = int(np.searchsorted(times, end - 1e-9, "left"))
    if not (end > start and first >= 0):
        raise GjmctlError(f"{run_label(run)}: the window {start}..{end} s is not in the run")
    inside = rates_inside_periods(run, first, last - first)
    torque = np.asarray(run["torque_command"], dtype=float)
    if "torque_applied" in run.channels and np.all(np.isfinite(run["torque_applied"][first:last])):
        torque = np.asarray(run["torque_applied"], dtype=float)
    figure, rate_axes = plt.subplots(figsize=(7.0, 3.6), layout="constrained")
    torque_axes = rate_axes.twinx()
    steps = slice(first, last + 1)
    torque_axes.step(
        times[steps], torque[steps, joint], where="post", color="tab:red", label="input torque τ"
    )
    rate_times = np.append(inside.times, times[last])
    rates = np.append(inside.theta_dot[:, joint], run["theta_dot"][last, joint])
    rate_axes.plot(rate_times, rates, "k-", label="angular velocity θ̇")
    rate_axes.plot(times[steps], run["theta_dot"][steps, joint], "ko", ms=3, label="θ̇ at kT")
    for k in range(first, last + 1):
        rate_axes.axvline(times[k], color="0.85", lw=0.8, zorder=0)
    rate_axes.set_xlabel("time t [s]")
    rate_axes.set_ylabel(f"θ̇ of joint {joint + 1} [rad/s]")
    torque_axes.set_ylabel(f"τ of joint {joint + 1} [N·m]", color="tab:red")
    rate_axes.set_title(f"{run_label(run)}: torque and rate of joint {joint + 1}, periods of T")
    handles = [
        *rate_axes.get_legend_handles_labels()[0],
        *torque_axes.get_legend_handles_labels()[0],
    ]
    rate_axes.legend(handles=handles, fontsize="small", loc="best")
    return figure
