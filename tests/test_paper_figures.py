"""The figures the paper draws and the docs show: Fig. 8(b), Fig. 10, Figs. 14(a)/16(a) snapshots.

Each is drawn by a function of gjmctl.viz from fresh run records, and the test reads the
drawn data back and compares it with the records (nothing is re-simulated by the figure):

* Fig. 8(b), ``plot_torque_and_rate``: joint 2 of ``planar_tracking`` over 4.0–4.1 s, the
  torque held over each period (a step) and θ̇ at the dense samples inside the periods;
  the torque steps are the recorded ``torque_applied`` and θ̇ changes inside every period
  while the torque does not.
* Fig. 10, ``plot_rate_difference``: θ̇ of ``planar_tracking_velocity`` minus θ̇ of
  ``planar_tracking`` per joint; the curves are the records' difference, and its size is
  the paper's: below the 5e-5 rad/s of Fig. 10's axes (±5 × 1e-5) and above 1e-6 (a
  difference that vanished would mean the servo run were the torque run).
* The snapshots, ``plot_motion(run, at=...)`` (``gjmctl plot --motion --at``): the outline
  labelled t = 4 s is the chain of the configuration recorded at 4 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.cli import main
from gjmctl.exceptions import GjmctlError
from gjmctl.sim import run_scenario
from gjmctl.viz.outline import place_robot
from gjmctl.viz.period_plot import plot_torque_and_rate
from gjmctl.viz.plots import plot_motion
from gjmctl.viz.recorded_models import recorded_robots
from gjmctl.viz.servo_plot import plot_rate_difference, rate_difference

#: Fig. 10's vertical axes reach ±5 × 1e-5 rad/s.
FIG10_AXIS = 5e-5


@pytest.fixture(scope="module")
def torque_run():
    return run_scenario("planar_tracking")


@pytest.fixture(scope="module")
def velocity_run():
    return run_scenario("planar_tracking_velocity")


def test_fig_8b_draws_joint_2s_held_torque_and_its_rate_inside_the_periods():
    run = run_scenario("planar_tracking", simulation__dense_samples=10, simulation__duration=4.2)
    figure = plot_torque_and_rate(run, 4.0, 4.1, joint=1)
    rate_axes, torque_axes = figure.axes
    torque = torque_axes.get_lines()[0].get_xydata()
    k = np.flatnonzero(np.isclose(run["time"], 4.0, atol=1e-9))[0]
    np.testing.assert_array_equal(torque[:, 1], run["torque_applied"][k : k + 11, 1])
    np.testing.assert_allclose(torque[[0, -1], 0], [4.0, 4.1], rtol=0, atol=1e-9)
    rate = rate_axes.get_lines()[0].get_ydata()
    np.testing.assert_array_equal(rate[:-1], run["dense_theta_dot"][k : k + 10, :, 1].reshape(-1))
    inside = rate[:-1].reshape(10, 10)
    assert np.all(np.ptp(inside, axis=1) > 0.0)  # the rate moves inside every period
    with pytest.raises(GjmctlError, match="not in the run"):
        plot_torque_and_rate(run, 4.1, 4.0)


def test_fig_10_draws_the_rate_difference_at_the_papers_size(torque_run, velocity_run):
    difference = rate_difference(torque_run, velocity_run)
    np.testing.assert_array_equal(difference, velocity_run["theta_dot"] - torque_run["theta_dot"])
    figure = plot_rate_difference(torque_run, velocity_run)
    for joint, axes in enumerate(figure.axes):
        np.testing.assert_array_equal(axes.get_lines()[0].get_ydata(), difference[:, joint])
    peak = np.abs(difference).max()
    assert 1e-6 < peak < FIG10_AXIS, peak  # measured 3.0e-5 rad/s (joint 1, 8.1 s)
    shorter = run_scenario("planar_tracking", simulation__period=0.02, simulation__duration=1.0)
    with pytest.raises(GjmctlError, match="different control instants"):
        rate_difference(shorter, velocity_run)


def test_the_snapshots_outline_the_configurations_recorded_at_those_times(tmp_path):
    run = run_scenario("coop_tracking", simulation__duration=8.5)
    figure = plot_motion(run, at=(0.0, 4.0, 8.0))
    lines = {line.get_label(): line for line in figure.axes[0].get_lines()}  # the last of each
    robot = recorded_robots(run)[-1]
    for moment in (4.0, 8.0):
        k = int(np.flatnonzero(np.isclose(run["time"], moment, atol=1e-9))[0])
        chain = place_robot(robot, robot.configurations(run)[k]).chain
        np.testing.assert_allclose(
            lines[f"t = {moment:g} s outline"].get_xydata(), chain[:, :2], rtol=0, atol=1e-12
        )
    with pytest.raises(GjmctlError, match=r"snapshot time 9\.0 s is outside the run"):
        plot_motion(run, at=(9.0,))
    path = tmp_path / "coop.npz"
    run_scenario("coop_tracking", path, simulation__duration=0.5)
    assert main(["plot", str(path), "--motion", "--at", "0.2", "-o", str(tmp_path / "s.png")]) == 0
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
