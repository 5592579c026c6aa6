"""The joint rates inside control periods (Fig. 8(b)): what one sample per period hides.

Under a torque held over [kT, (k+1)T) the joint rates change inside the period;
rates converted from that torque once per period and held by velocity servos
(T1 = T) are constant over it, while the two-rate conversion (40) at T1 = T/n
follows the change in n steps (docs/theory.md#two-rate).
:func:`rates_inside_periods` replays periods of a held-torque run from its
record — the recorded state and applied torque at kT, the recorded model and
the scenario's plant step — with the plant's dense output
(:func:`gjmctl.dense.advance_dense`); :func:`plot_rates_inside_periods` draws
them with the rates that velocity-servo runs of the same experiment held.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from gjmctl.dense import advance_dense
from gjmctl.exceptions import GjmctlError
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.record import RunRecord
from gjmctl.sim.spec import parse_scenario
from gjmctl.viz.model import recorded_robots, require_channels, run_label


class PeriodRates(NamedTuple):
    """θ̇ sampled inside consecutive control periods of a held-torque run."""

    times: np.ndarray
    """Sampling instants, shape (periods × samples,) [s]."""
    theta_dot: np.ndarray
    """θ̇ at those instants, shape (periods × samples, n) [rad/s]."""


def rates_inside_periods(run: RunRecord, first: int, periods: int, samples: int) -> PeriodRates:
    """Replay periods ``first`` … ``first + periods − 1`` of a held-torque run, sampled inside.

    Args:
        run: A single-robot run on the held-torque plant (``meta["plant"] == "torque"``).
        first: Index k of the first period (its start is kT).
        periods: How many consecutive periods.
        samples: Instants per period (j T / samples, j = 0 … samples − 1).

    Raises:
        GjmctlError: The run is not a single-robot held-torque run, or the
            periods are not in it.
    """
    require_channels(run, ("time", "q", "v", "torque_applied"))
    if run.meta.get("plant") != "torque" or "tree_q" in run.channels:
        raise GjmctlError(
            f"{run_label(run)}: rates inside a period are replayed for single-robot runs on "
            f"the held-torque plant, not plant {run.meta.get('plant')!r}"
        )
    if not (0 <= first and periods >= 1 and first + periods < run.steps):
        raise GjmctlError(
            f"{run_label(run)}: periods {first}..{first + periods - 1} are not all in the run "
            f"(it has {run.steps - 1} periods)"
        )
    simulation = parse_scenario(run.meta["scenario_text"], None).simulation
    period = simulation.period
    plant = TorquePlant(recorded_robots(run)[0].robot, max_step=simulation.max_step or period)
    times, rates = [], []
    for k in range(first, first + periods):
        state = PlantState(run["q"][k], run["v"][k])
        dense = advance_dense(plant, state, run["torque_applied"][k], period, samples)
        times.append(run["time"][k] + dense.times)
        rates.append(dense.theta_dot)
    return PeriodRates(np.concatenate(times), np.concatenate(rates))


def plot_rates_inside_periods(
    run: RunRecord,
    first: int,
    periods: int = 3,
    joint: int = 0,
    servo_runs: Sequence[RunRecord] = (),
    labels: Sequence[str] = (),
    samples: int = 50,
) -> Figure:
    """θ̇ of one joint inside periods of a held-torque run, and servo runs' held rates.

    Draws the held-torque run's rate inside each period (dense output), its
    samples at kT, and for each velocity-servo run the first rate command of
    each period (``rate_command``), held over T1 (a step of T1 = T when T1 = T).

    Args:
        run: The held-torque run (see :func:`rates_inside_periods`).
        first: Index of the first period drawn.
        periods: Number of periods drawn.
        joint: Index of the joint drawn.
        servo_runs: Velocity-servo runs of the same experiment.
        labels: Their legend labels (default: their scenario names).
        samples: Instants per period of the dense output.
    """
    inside = rates_inside_periods(run, first, periods, samples)
    figure, axes = plt.subplots(figsize=(7.0, 3.6), layout="constrained")
    axes.plot(inside.times, inside.theta_dot[:, joint], "k-", label=f"{run_label(run)} (held τ)")
    steps = slice(first, first + periods + 1)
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
