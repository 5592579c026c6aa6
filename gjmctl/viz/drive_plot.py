"""What velocity servos with a torque behind them pay: drive torque and tracking, side by side.

Section 6's argument for the two-rate conversion: rate commands held over T step by T
times the acceleration at each kT, and a drive that follows them within its time constant
asks for a torque that many times larger than rate commands refreshed at every T1. Runs on
``[simulation] servo = "torque"`` record each period's largest drive torque
(``torque_applied``, gjmctl/torque_servo.py); this draws, for two or more runs of one
experiment, each robot's largest drive torque per period and the tracking error::

    drives = {"simulation__servo": "torque", "simulation__servo_time_constant": 1e-3 / 3}
    two_rate = gjmctl.run_scenario("planar_tracking_velocity", **drives)
    held = gjmctl.run_scenario("planar_tracking_velocity", simulation__rate_period=0.01, **drives)
    plot_drive_torques([two_rate, held], ["two-rate at T1", "held over T"])
"""

from __future__ import annotations

import itertools

import matplotlib

matplotlib.use("Agg")

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from gjmctl.exceptions import GjmctlError
from gjmctl.record import RunRecord
from gjmctl.viz.recorded_models import require_channels, run_label


def drive_torques(run: RunRecord) -> np.ndarray:
    """Each robot's largest |drive torque| over its joints, period by period [N·m].

    Returns:
        Shape (steps, robots); NaN where no torque is recorded (a locked robot's joints,
        or the last instant).

    Raises:
        RunRecordError: The record lacks ``torque_applied``.
        GjmctlError: The run recorded no drive torque (not ``servo = "torque"``).
    """
    require_channels(run, ("time", "torque_applied"))
    torque = np.abs(np.asarray(run["torque_applied"], dtype=float))
    if np.isnan(torque).all():
        raise GjmctlError(
            f"{run_label(run)} recorded no drive torque: its servos have none behind them "
            "(run it with [simulation] servo = 'torque')"
        )
    robots = run.meta.get("robots") or [{"q_slice": [0, 7 + torque.shape[1]]}]
    columns = np.cumsum([0] + [int(r["q_slice"][1]) - int(r["q_slice"][0]) - 7 for r in robots])
    peaks = np.full((torque.shape[0], len(robots)), np.nan)
    for h, (first, last) in enumerate(itertools.pairwise(columns)):
        block = torque[:, first:last]
        recorded = ~np.isnan(block).all(axis=1)
        peaks[recorded, h] = np.nanmax(block[recorded], axis=1)
    return peaks


def plot_drive_torques(runs: Sequence[RunRecord], labels: Sequence[str]) -> Figure:
    """One panel a robot of its largest drive torque per period, then ‖e_L‖, each run a line.

    Args:
        runs: Runs of one experiment on torque servos (the same robots).
        labels: One legend entry a run.

    Raises:
        RunRecordError: A record lacks ``time``, ``torque_applied`` or ``position_error``.
        GjmctlError: A run recorded no drive torque, the runs' robots differ, or the labels
            are not one a run.
    """
    if len(labels) != len(runs) or not runs:
        raise GjmctlError(f"give one label a run: {len(runs)} runs, {len(labels)} labels")
    torques = [drive_torques(run) for run in runs]
    if len({t.shape[1] for t in torques}) != 1:
        raise GjmctlError("the runs' robots differ: compare runs of one experiment")
    for run in runs:
        require_channels(run, ("position_error",))
    robots = torques[0].shape[1]
    figure, axes = plt.subplots(robots + 1, 1, figsize=(7.5, 1.9 * (robots + 1) + 0.7))
    figure.set_layout_engine("constrained")
    colors = [f"C{i}" for i in (0, 3, 2, 1, 4, 5)][: len(runs)]
    for run, torque, label, color in zip(runs, torques, labels, colors, strict=False):
        time = np.asarray(run["time"], dtype=float)
        for h in range(robots):
            axes[h].plot(time, torque[:, h], color=color, lw=0.8, label=label)
        error = np.linalg.norm(np.asarray(run["position_error"], dtype=float), axis=1)
        axes[-1].semilogy(time, np.maximum(error, 1e-12), color=color, lw=0.9, label=label)
    for h in range(robots):
        name = "drives" if robots == 1 else f"robot {h + 1}'s drives"
        axes[h].set_ylabel(f"{name}\nmax |τ| [N·m]")
    axes[-1].set_ylabel("‖e_L‖ [m]")
    axes[-1].set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    figure.suptitle(f"{run_label(runs[0])}: drive torque and tracking")
    return figure
