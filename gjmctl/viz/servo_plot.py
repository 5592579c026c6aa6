"""Fig. 10: the joint rates of a velocity-servo run against those of the torque-input run.

The paper's Fig. 10 draws, joint by joint, the difference between the joint angular
velocities of experiment 4.2 (law (38) converted by (40) for velocity servos at T1) and of
experiment 4.1's torque-input run of the same law: of the order of 1e-5 rad/s. Read from
the two records only, at their common control instants kT::

    torque = gjmctl.run_scenario("planar_tracking")
    velocity = gjmctl.run_scenario("planar_tracking_velocity")
    plot_rate_difference(torque, velocity)
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from gjmctl.exceptions import GjmctlError
from gjmctl.record import RunRecord
from gjmctl.viz.recorded_models import require_channels, run_label


def rate_difference(torque_run: RunRecord, velocity_run: RunRecord) -> np.ndarray:
    """θ̇ of the velocity-servo run minus θ̇ of the torque-input run at each kT [rad/s].

    Args:
        torque_run: The torque-input run.
        velocity_run: The velocity-servo run of the same experiment.

    Returns:
        Shape (steps, n): the difference at the instants both records hold.

    Raises:
        RunRecordError: A record lacks ``time`` or ``theta_dot``.
        GjmctlError: The records' control instants or joint counts differ.
    """
    for run in (torque_run, velocity_run):
        require_channels(run, ("time", "theta_dot"))
    steps = min(torque_run.steps, velocity_run.steps)
    times = np.asarray(torque_run["time"][:steps], dtype=float)
    torque_rates = np.asarray(torque_run["theta_dot"][:steps], dtype=float)
    velocity_rates = np.asarray(velocity_run["theta_dot"][:steps], dtype=float)
    if torque_rates.shape != velocity_rates.shape or not np.allclose(
        times, velocity_run["time"][:steps], rtol=0.0, atol=1e-9
    ):
        raise GjmctlError(
            f"{run_label(torque_run)} and {run_label(velocity_run)} have different control "
            "instants or joints; compare runs of one experiment at the same period T"
        )
    return velocity_rates - torque_rates


def plot_rate_difference(torque_run: RunRecord, velocity_run: RunRecord) -> Figure:
    """One panel a joint: θ̇ (velocity servos) − θ̇ (torque input) against time (Fig. 10).

    Args:
        torque_run: The torque-input run.
        velocity_run: The velocity-servo run of the same experiment.

    Raises:
        RunRecordError: A record lacks ``time`` or ``theta_dot``.
        GjmctlError: The records' control instants or joint counts differ.
    """
    difference = rate_difference(torque_run, velocity_run)
    times = np.asarray(torque_run["time"][: difference.shape[0]], dtype=float)
    joints = difference.shape[1]
    figure, axes = plt.subplots(joints, 1, figsize=(7.0, 1.9 * joints + 0.6), sharex=True)
    figure.set_layout_engine("constrained")
    for joint, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(times, difference[:, joint], color=f"C{joint}")
        ax.set_ylabel(f"joint {joint + 1}\n[rad/s]")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("time t [s]")
    figure.suptitle(f"joint-rate difference: {run_label(velocity_run)} − {run_label(torque_run)}")
    return figure
