"""The figure of the rates inside the control periods (Fig. 8(b)) reads run records only.

gjmctl.viz.period_plot draws θ̇ inside each period from a held-torque run recorded
with ``[simulation] dense_samples = N`` (channels ``dense_time``, ``dense_theta_dot``),
not from a replay of the plant. Checks:

* the rates it reads are the record's dense samples, from a run saved and loaded back;
* they are what the former replay gave (advance_dense from the recorded state and
  torque of a run without samples): within 1e-12 rad/s (measured 7.9e-18 here;
  2.6e-14 over the whole 15 s of planar_tracking and 4.3e-15 in the docs figure's
  periods 806-808, where the run without samples takes the compiled period, whose
  state differs from the Python step's in the last bits);
* a record without the dense channels gives a one-line RunRecordError that names
  the run to make and the setting;
* the module imports nothing from gjmctl.sim, gjmctl.plant or gjmctl.dense.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from gjmctl.exceptions import GjmctlError, RunRecordError
from gjmctl.record import load_run
from gjmctl.sim import run_scenario
from gjmctl.viz import period_plot
from gjmctl.viz.period_plot import plot_rates_inside_periods, rates_inside_periods

SAMPLES = 10
SHORT = {"simulation__duration": 0.1}


@pytest.fixture(scope="module")
def held(tmp_path_factory):
    """planar_tracking over 0.1 s with 10 samples a period, saved and loaded back."""
    path = tmp_path_factory.mktemp("period_plot") / "held.npz"
    run_scenario("planar_tracking", path, simulation__dense_samples=SAMPLES, **SHORT)
    return load_run(path)


def test_the_rates_inside_the_periods_are_the_records_samples(held):
    inside = rates_inside_periods(held, 2, 3)
    assert inside.times.shape == (3 * SAMPLES,) and inside.theta_dot.shape == (3 * SAMPLES, 3)
    np.testing.assert_array_equal(inside.theta_dot, held["dense_theta_dot"][2:5].reshape(-1, 3))
    np.testing.assert_array_equal(inside.times, held["dense_time"][2:5].reshape(-1))
    np.testing.assert_array_equal(inside.theta_dot[::SAMPLES], held["theta_dot"][2:5])
    np.testing.assert_allclose(inside.times[::SAMPLES], held["time"][2:5], rtol=0, atol=1e-15)
    with pytest.raises(GjmctlError, match="not all in the run"):
        rates_inside_periods(held, 8, 3)  # period 10 is the run's last instant: none follows


def test_they_are_what_a_replay_of_the_plant_gives(held):
    """The former figure replayed each period from a record without samples: the same curves."""
    from gjmctl.dense import advance_dense
    from gjmctl.plant import PlantState, TorquePlant
    from gjmctl.viz.recorded_models import recorded_robots

    plain = run_scenario("planar_tracking", **SHORT)
    assert "dense_theta_dot" not in plain.channels
    plant = TorquePlant(recorded_robots(plain)[0].robot, max_step=plain.meta["period"])
    inside = rates_inside_periods(held, 0, held.steps - 1).theta_dot
    replayed = np.concatenate(
        [
            advance_dense(
                plant,
                PlantState(plain["q"][k], plain["v"][k]),
                plain["torque_applied"][k],
                plain.meta["period"],
                SAMPLES,
            ).theta_dot
            for k in range(plain.steps - 1)
        ]
    )
    assert np.abs(inside - replayed).max() < 1e-12  # [rad/s]
    assert np.ptp(inside.reshape(-1, SAMPLES, 3), axis=1).max() > 5e-6  # 8.4e-6: they vary in T


def test_the_figure_draws_the_held_run_and_the_servos_held_rates(held):
    servo = run_scenario("planar_tracking_velocity_once", **SHORT)
    figure = plot_rates_inside_periods(held, 2, 3, servo_runs=[servo], labels=["T1 = T"])
    lines = figure.axes[0].get_lines()
    assert len(lines) == 2 + 3  # the rate inside T, the samples at kT, one held rate per period
    curve = lines[0].get_xydata()
    np.testing.assert_array_equal(curve[:-1, 1], held["dense_theta_dot"][2:5, :, 0].reshape(-1))
    np.testing.assert_array_equal(curve[-1], [held["time"][5], held["theta_dot"][5, 0]])
    assert lines[2].get_ydata()[0] == servo["rate_command"][2, 0]


@pytest.mark.parametrize("scenario", ["planar_tracking", "planar_tracking_velocity_once"])
def test_a_record_without_samples_inside_says_which_run_to_make(scenario):
    run = run_scenario(scenario, **SHORT)
    for draw in (
        lambda: rates_inside_periods(run, 2, 3),
        lambda: plot_rates_inside_periods(run, 2),
    ):
        with pytest.raises(RunRecordError, match=r"dense_samples = N.*planar_tracking") as error:
            draw()
        message = str(error.value)
        assert "\n" not in message and "dense_theta_dot" in message and scenario in message


def test_it_reads_the_channels_dense_samples_record():
    from gjmctl.record_schema import DENSE_CHANNELS

    assert set(period_plot.INSIDE_CHANNELS) <= set(DENSE_CHANNELS)


def test_it_imports_no_simulation_or_plant_module():
    """Records only: no module that runs or replays a plant (gjmctl.sim, .plant, .dense)."""
    tree = ast.parse(Path(period_plot.__file__).read_text())
    imported = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):  # `from gjmctl import sim` counts as gjmctl.sim
            imported += [f"{node.module}.{alias.name}" for alias in node.names]
    assert "gjmctl.record.RunRecord" in imported  # the walk sees the module's imports
    forbidden = ("gjmctl.sim", "gjmctl.plant", "gjmctl.dense")
    assert not [
        name
        for name in imported
        if name in forbidden or name.startswith(tuple(f"{module}." for module in forbidden))
    ]
