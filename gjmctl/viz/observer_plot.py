"""Reading the disturbance observers (docs/theory.md#observed-wrench): estimate against share.

Robot h's estimate f̂ʰ converges to fʰ = w_h + A_h (F_ext − Σ_j w_j): its own
grasp wrench plus its share of what the robots leave to the object. Only the sum
over the robots is the external wrench, so robot h's share of it is read from all
the estimates, ``A_h Σ_j f̂ʲ``, not from f̂ʰ alone. :func:`plot_observer_shares`
draws, per task row, each robot's estimate (solid) beside that share (dashed)
and, when the record names its constant external wrench (``meta["object_wrench"]``),
``A_h F_ext`` through the observer's filter (dotted): what the share should read.
The figure of the docs (``docs/img/coop_velocity_wrench_shares.png``) is::

    run = gjmctl.run_scenario("coop_velocity", coop__object_wrench=[30, -20, 0, 0, 0, 15])
    plot_observer_shares(run, "coop_velocity_wrench_shares.png")
"""

from __future__ import annotations

import os
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from gjmctl.coop.observer import first_order_filter
from gjmctl.exceptions import RunRecordError
from gjmctl.record import RunRecord
from gjmctl.viz.histories import task_components
from gjmctl.viz.plots import save_figure
from gjmctl.viz.recorded_models import run_label

#: Row names of a wrench [F; M], world axes, about the object's CoM.
WRENCH_ROWS = ("force x [N]", "force y [N]", "force z [N]", "moment x [N·m]", "moment y [N·m]",
               "moment z [N·m]")  # fmt: skip


class ObserverShares(NamedTuple):
    """Each robot's estimate and its share of the external wrench, per record row."""

    estimates: np.ndarray
    """f̂ʰ, shape (steps, robots, 6) [N, N·m]."""
    shares: np.ndarray
    """A_h Σ_j f̂ʲ: robot h's share of the external wrench read from all the estimates."""
    expected: np.ndarray | None
    """A_h F_ext through the observer's filter, when the record names F_ext; else None."""


def observer_shares(run: RunRecord) -> ObserverShares:
    """The estimates of a cooperative run with observers, and the shares they give.

    Raises:
        RunRecordError: The record has no observer estimates (not a cooperative
            velocity-servo run); the message names the run.
    """
    if "estimated_wrench" not in run.channels:
        raise RunRecordError(
            f"{run_label(run)} has no observer estimates (channel estimated_wrench): "
            "record a cooperative run with velocity servos, e.g. coop_velocity"
        )
    estimates = np.asarray(run["estimated_wrench"], dtype=float)
    share = np.array([robot["share"] for robot in run.meta["robots"]], dtype=float)
    shares = share[None] * estimates.sum(axis=1, keepdims=True)
    expected = None
    wrench = run.meta.get("object_wrench")
    if wrench is not None:
        constant = np.ones((estimates.shape[0], 1)) * np.asarray(wrench, dtype=float)
        filtered = first_order_filter(
            constant, run.meta["period"], run.meta["observer_time_constant"]
        )
        expected = share[None] * filtered[:, None, :]
    return ObserverShares(estimates, shares, expected)


def plot_observer_shares(run: RunRecord, path: str | os.PathLike | None = None) -> Figure:
    """Each robot's f̂ʰ (solid) against its share A_h Σ_j f̂ʲ (dashed), per task row.

    Args:
        run: A cooperative velocity-servo run with observers.
        path: Save the figure here (``.png``, ``.pdf`` or ``.svg``), atomically.

    Raises:
        RunRecordError: The record has no observer estimates.
    """
    reading = observer_shares(run)
    time = np.asarray(run["time"], dtype=float)
    linear, angular = task_components(run)
    rows = [*linear, *(3 + axis for axis in angular)]
    figure, axes = plt.subplots(len(rows), 1, figsize=(8.0, 2.6 * len(rows)), sharex=True)
    for panel, row in zip(np.atleast_1d(axes), rows, strict=True):
        for h in range(reading.estimates.shape[1]):
            colour = f"C{h % 10}"
            panel.plot(time, reading.estimates[:, h, row], color=colour, label=f"robot {h} f̂ʰ")
            panel.plot(time, reading.shares[:, h, row], "--", color=colour,
                       label=f"robot {h} A_h Σ f̂ʲ")  # fmt: skip
            if reading.expected is not None:
                panel.plot(time, reading.expected[:, h, row], ":", color="black", linewidth=0.8,
                           label="A_h F_ext, filtered" if h == 0 else None)  # fmt: skip
        panel.set_ylabel(WRENCH_ROWS[row])
        panel.grid(alpha=0.3)
        panel.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    np.atleast_1d(axes)[-1].set_xlabel("time t [s]")
    figure.suptitle(f"{run_label(run)}: each robot's estimate and its share of F_ext")
    figure.tight_layout()
    if path is not None:
        save_figure(figure, path)
    return figure
