"""Experiments 4.1 and 4.2 (Fig. 5-10) on robot B: tracking a straight line with the disc.

Peak errors are |e_L| in the plane over the motion (0-10 s) and near the
target (10-12 s), as the paper compares them. Measured (this model):
Case 1 30.1 mm / 42 µm, Case 2 15.0 mm / 20 µm, Case 3 18.1 mm / 57 µm,
law (38) 11.8 mm / 41 µm.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.sim import run_scenario
from gjmctl.viz.period_plot import rates_inside_periods

SCENARIOS = ("planar_case1", "planar_case2", "planar_case3", "planar_tracking")


@pytest.fixture(scope="module")
def runs():
    return {name: run_scenario(name) for name in SCENARIOS}


def peak_error(record, start: float, end: float) -> float:
    time = record["time"]
    window = (time >= start) & (time <= end)
    return float(np.linalg.norm(record["position_error"][window, :2], axis=1).max())


def test_desired_speed_peaks_near_0_3_m_per_s(runs):
    speed = np.linalg.norm(runs["planar_case1"]["target_linear_velocity"], axis=1)
    assert speed.max() == pytest.approx(0.30, abs=0.005)


def test_stiffer_or_less_damped_gains_track_better_during_the_motion(runs):
    case1 = peak_error(runs["planar_case1"], 0.0, 10.0)
    assert peak_error(runs["planar_case2"], 0.0, 10.0) < case1
    assert peak_error(runs["planar_case3"], 0.0, 10.0) < case1
    assert case1 < 0.05  # "a few 1e-2 m"


def test_the_variable_gain_law_beats_case_1_during_motion_and_at_the_target(runs):
    assert peak_error(runs["planar_tracking"], 0.0, 10.0) < peak_error(
        runs["planar_case1"], 0.0, 10.0
    )
    assert peak_error(runs["planar_tracking"], 10.0, 12.0) < peak_error(
        runs["planar_case1"], 10.0, 12.0
    )


def test_less_damping_settles_slightly_worse_near_the_target(runs):
    near1 = peak_error(runs["planar_case1"], 10.0, 12.0)
    assert near1 < peak_error(runs["planar_case3"], 10.0, 12.0) < 3 * near1
    assert near1 < 1e-3  # "errors ~1e-4"


@pytest.mark.xfail(
    strict=True,
    reason="disagrees with the paper: doubling k_L with the same damping halves the lag of the "
    "stiffness-damping loop, so Case 2 settles better than Case 1 in this model (20 vs 42 µm), "
    "for every path end from 10.0 to 10.2 s (test_no_path_timing_makes_case_2_settle_worse)",
)
def test_stiffer_gains_settle_slightly_worse_near_the_target(runs):
    assert peak_error(runs["planar_case2"], 10.0, 12.0) > peak_error(
        runs["planar_case1"], 10.0, 12.0
    )


#: Path durations [s] around the figure's window start, and the Case 1 peak each gives
#: over 10-12 s (measured: 42, 61, 209 µm; the paper's axes read ~1e-4 m at 10.1-10.2 s).
PATH_ENDS = (10.0, 10.1, 10.2)


def test_no_path_timing_makes_case_2_settle_worse():
    """Fig. 6's size: a path ending later puts Case 1 at the paper's ~1e-4 m, not the order.

    With the path ending at 10.0 s (the scenario) Case 1 peaks at 42 µm over 10-12 s,
    2.4x below the paper's ~1e-4; ending at 10.1-10.2 s gives 61-209 µm, the figure's
    size. At none of these does Case 2 settle worse than Case 1, as the paper reports.
    """
    for end in PATH_ENDS:
        case1 = peak_error(run_scenario("planar_case1", target__duration=end), 10.0, 12.0)
        case2 = peak_error(run_scenario("planar_case2", target__duration=end), 10.0, 12.0)
        assert case2 < case1, end
    later = peak_error(run_scenario("planar_case1", target__duration=PATH_ENDS[-1]), 10.0, 12.0)
    assert 1e-4 < later < 3e-4  # the paper's axis size is reached by a later path end


def test_velocity_servo_joints_follow_the_torque_run(runs):
    """Two-rate (40) at T1 = 1 ms: joint rates within 1e-4 rad/s of the torque-input run."""
    servo = run_scenario("planar_tracking_velocity")
    torque = runs["planar_tracking"]
    assert np.abs(servo["theta_dot"] - torque["theta_dot"]).max() < 1e-4
    assert peak_error(servo, 0.0, 10.0) < 1.05 * peak_error(torque, 0.0, 10.0)


def test_rates_held_over_a_period_miss_the_varying_rate():
    """§two-rate and Fig. 8(b); the quantity, stated beforehand: the joint-rate error.

    Against the torque-input run (planar_tracking, recorded with dense_samples = 20):
    under its held torque the rates change inside each period (its dense
    output: by up to 5.8e-4 rad/s).
    Converted once per period and held over T (planar_tracking_velocity_once,
    T1 = T) they miss it by 3.0e-4 rad/s at kT and 3.1e-4 inside T; the
    two-rate conversion (40) at T1 = T/10 (planar_tracking_velocity) by 3.0e-5:
    an O(T1) error, 10x smaller. The tracking error is the same to 0.1 %: what
    the once-per-period conversion gets wrong is the rates, not the path.
    """
    torque = run_scenario("planar_tracking", simulation__dense_samples=20)  # θ̇ inside T too
    once = run_scenario("planar_tracking_velocity_once")
    two_rate = run_scenario("planar_tracking_velocity")
    at_samples = {
        name: float(np.abs(run["theta_dot"] - torque["theta_dot"]).max())
        for name, run in (("once", once), ("two_rate", two_rate))
    }
    assert 8.0 < at_samples["once"] / at_samples["two_rate"] < 12.0, at_samples
    inside = rates_inside_periods(torque, 0, torque.steps - 1)
    held = np.repeat(once["rate_command"][:-1], 20, axis=0)  # each held over its period
    missed = float(np.abs(inside.theta_dot - held).max())
    assert missed >= at_samples["once"]  # the error inside T is at least that at kT
    variation = np.ptp(inside.theta_dot.reshape(torque.steps - 1, 20, -1), axis=1).max()
    assert variation > 10.0 * at_samples["two_rate"]  # what T1 = T/10 follows and T1 = T cannot
    for run in (once, two_rate):
        assert peak_error(run, 0.0, 10.0) == pytest.approx(peak_error(torque, 0.0, 10.0), rel=1e-3)
