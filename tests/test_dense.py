"""Dense output of the held-torque plant (gjmctl.dense): the state inside a period.

Robot A from a random state under random held torques (up to 50 N·m), one
period T = 0.01 s, 20 samples, on the fixed-step plant (four 2.5 ms RK4 steps)
and on the error-controlled one (2.5 ms at most: this period takes 99 steps of
unequal length). Checks:

* the end state is the one ``TorquePlant.advance`` gives, bit for bit (the
  same steps, from the same first proposal);
* the first sample is the start state exactly;
* every sample against the plant at a 64× finer step advanced to that instant:
  θ̇ within 5e-8 rad/s (measured 2.0e-8 mid-step: the cubic Hermite
  interpolant's O(h⁴) error; 1.3e-9 at the step ends, the RK4 error), θ within
  1e-8 rad (measured 2.6e-9);
* the rates do vary inside the period (by 1.1 rad/s here): what one sample per
  period cannot show.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.dense import advance_dense, hermite
from gjmctl.plant import PlantState, TorquePlant
from tests.conftest import robot_named

PERIOD, STEP, SAMPLES = 0.01, 0.0025, 20


@pytest.fixture(scope="module", params=[False, True], ids=["fixed", "adaptive"])
def case(request):
    robot = robot_named("sixdof")
    rng = np.random.default_rng(4)
    start = robot.state(rng.uniform(-1.0, 1.0, 6), rng.uniform(-1.0, 1.0, 6))
    torque = rng.uniform(-50.0, 50.0, 6)
    plant = TorquePlant(robot, max_step=STEP, adaptive=request.param)
    state = PlantState(start.q, start.v)
    dense = advance_dense(plant, state, torque, PERIOD, SAMPLES)
    steps = plant.count.accepted
    assert steps > 4 if request.param else steps == 4  # the adaptive steps are not the grid
    return robot, plant, state, torque, dense


def test_the_hermite_basis_interpolates_cubics_exactly():
    s = np.linspace(0.0, 1.0, 11)
    h00, h10, h01, h11 = hermite(s)
    cubic, slope = (lambda x: 2 - x + 3 * x**2 - 5 * x**3), (lambda x: -1 + 6 * x - 15 * x**2)
    interpolated = h00 * cubic(0.0) + h10 * slope(0.0) + h01 * cubic(1.0) + h11 * slope(1.0)
    np.testing.assert_allclose(interpolated, cubic(s), rtol=0, atol=1e-14)


def test_the_end_state_is_the_plants(case):
    _, plant, state, torque, dense = case
    plant.begin()  # the first step proposed as for dense output's period
    end = plant.advance(state, torque, PERIOD)
    np.testing.assert_array_equal(dense.state.q, end.q)
    np.testing.assert_array_equal(dense.state.v, end.v)


def test_samples_match_a_finer_plant(case):
    robot, _, state, torque, dense = case
    np.testing.assert_allclose(dense.times, PERIOD * np.arange(SAMPLES) / SAMPLES)
    np.testing.assert_array_equal(dense.theta[0], state.q[7:])
    np.testing.assert_array_equal(dense.theta_dot[0], state.v[6:])
    fine = TorquePlant(robot, max_step=STEP / 64, adaptive=False)
    samples = zip(dense.times[1:], dense.theta[1:], dense.theta_dot[1:], strict=True)
    for time, theta, theta_dot in samples:
        reference = fine.advance(state, torque, time)
        assert np.abs(reference.v[6:] - theta_dot).max() < 5e-8, time
        assert np.abs(reference.q[7:] - theta).max() < 1e-8, time


def test_the_rates_vary_inside_a_period(case):
    dense = case[-1]
    assert np.ptp(dense.theta_dot, axis=0).max() > 0.5  # [rad/s]: 1.1 measured


def test_a_scenario_records_the_samples_inside_its_periods(python_loop):
    """[simulation] dense_samples = 20: the record's dense channels are the plant's dense output.

    The run itself is unchanged (the same plant steps: every channel equal to the run
    without samples, bit for bit, both through the loop's Python step, which dense output
    always takes), the first sample of each period is the state at kT, and the
    samples are what advance_dense gives from the recorded state and torque.
    """
    from gjmctl.record_schema import DENSE_CHANNELS
    from gjmctl.sim import run_scenario

    plain = run_scenario("sixdof_basic", simulation__duration=0.2)
    dense = run_scenario("sixdof_basic", simulation__duration=0.2, simulation__dense_samples=20)
    assert set(dense.channels) == set(plain.channels) | set(DENSE_CHANNELS)
    for channel in plain.channels:
        np.testing.assert_array_equal(dense[channel], plain[channel], err_msg=channel)
    assert dense["dense_theta_dot"].shape == (21, 20, 6)
    np.testing.assert_array_equal(dense["dense_theta_dot"][:-1, 0], dense["theta_dot"][:-1])
    np.testing.assert_array_equal(dense["dense_theta"][:-1, 0], dense["q"][:-1, 7:])
    assert np.isnan(dense["dense_theta_dot"][-1]).all()  # no period follows the last instant
    np.testing.assert_allclose(dense["dense_time"][3], 0.03 + 0.0005 * np.arange(20))
    robot = robot_named("sixdof")
    k = 7
    replay = advance_dense(
        TorquePlant(robot, max_step=STEP),
        PlantState(dense["q"][k], dense["v"][k]),
        dense["torque_applied"][k],
        PERIOD,
        20,
    )
    # the run carried its compensated sums' lost rounding into period k, the replay starts
    # with none (gjmctl.integrator.Compensation): the same steps, to a few ulps
    np.testing.assert_allclose(replay.theta_dot, dense["dense_theta_dot"][k], rtol=2e-15)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"simulation__dense_samples": -1}, r"a whole number ≥ 0"),
        ({"simulation__dense_samples": 5000}, r"at most 1000"),
        ({"simulation__dense_samples": 1.5}, r"a whole number"),
        ({"simulation__dense_samples": 1000, "simulation__duration": 200.0}, r"at most 1e\+07"),
    ],
)
def test_bad_dense_samples_are_named(overrides, message):
    from gjmctl.exceptions import ScenarioError
    from gjmctl.sim import run_scenario

    with pytest.raises(ScenarioError, match=rf"dense_samples.*{message}"):
        run_scenario("sixdof_basic", **{"simulation__duration": 0.05, **overrides})


def test_dense_samples_need_the_held_torque_plant():
    from gjmctl.exceptions import ScenarioError
    from gjmctl.sim import run_scenario

    for name in ("planar_tracking_velocity", "coop_basic"):
        with pytest.raises(ScenarioError, match="dense_samples = 20 records the held-torque"):
            run_scenario(name, simulation__duration=0.05, simulation__dense_samples=20)
