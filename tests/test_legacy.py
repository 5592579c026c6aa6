"""Records written by main before the one-pipeline redesign still load, plot, play and replay.

``tests/fixtures/legacy`` holds files written by commit 38ae9c2 (format
``gjmctl-run-1``): ``sixdof_basic`` shortened to 0.5 s and ``coop_velocity``
shortened to 0.2 s, run with today's scenario and URDF wording (comments and
descriptions only; every channel within 5e-13 of the first files that commit
wrote). The sweep folder beside them is tested in the sweep tests.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import gjmctl
from gjmctl.sim.spec import parse_scenario

LEGACY = Path(__file__).parent / "fixtures" / "legacy"
RECORDS = ("sixdof_basic_v1.npz", "coop_velocity_v1.npz")


@pytest.mark.parametrize("name", RECORDS)
def test_a_legacy_record_loads_plots_and_plays(name, tmp_path):
    matplotlib.use("Agg")
    path = tmp_path / name
    shutil.copy(LEGACY / name, path)  # never write next to the fixture
    record = gjmctl.load_run(path)
    assert record.meta["format"] == "gjmctl-run-1" and record.complete
    if name.startswith("coop_velocity"):  # its observer's estimate was written observer_wrench
        assert "estimated_wrench" in record.channels
        assert not {"observer_wrench", "observed_wrench"} & set(record.channels)
    figure = gjmctl.plot_run(record)
    assert figure.axes
    page = Path(gjmctl.export_html(record, tmp_path / "page.html"))
    assert "meshcat" in page.read_text().lower()


@pytest.mark.parametrize("name", RECORDS)
def test_a_legacy_record_replays_to_the_same_numbers(name):
    """The scenario text a legacy record keeps parses with today's spec and reruns it.

    The record was made by the old plant (classical RK4, second order in the
    base pose); today's is fourth order (docs/theory.md#lie-group-rk4). So
    the replay is held to the old integrator's own error, measured here against
    today's plant at an eighth of the step (whose error is 4000× below today's
    at the step): in every channel, today's record is as close to that
    reference as the old one or closer (no loss of accuracy; 1 % slack for
    channels whose error in both plants is the joints' RK4 error, the same in
    both schemes: measured, the torque's errors agree to 4e-7 of each other),
    and so within about twice the old error of the old record; never tighter
    than 1e-9 of the channel's largest magnitude (the redesign reorders
    arithmetic, measured ≤ 3e-11). Total momentum stays below 1e-8 (rounding
    noise by design).
    """
    old = gjmctl.load_run(LEGACY / name)
    scenario = parse_scenario(old.meta["scenario_text"], None)
    new = gjmctl.run_scenario(scenario)
    simulation = scenario.simulation
    step = simulation.max_step or simulation.rate_period or simulation.period
    fine = gjmctl.run_scenario(scenario, simulation__max_step=step / 8)
    assert new.steps == old.steps
    for channel, values in old.channels.items():
        if channel.startswith("momentum") or channel == "center_of_mass":
            continue
        values = np.asarray(values, dtype=float)
        scale = max(float(np.nanmax(np.abs(values), initial=0.0)), 1e-300)
        assert np.array_equal(np.isnan(new[channel]), np.isnan(values)), channel
        old_error = np.nanmax(np.abs(fine[channel] - values), initial=0.0)
        new_error = np.nanmax(np.abs(fine[channel] - new[channel]), initial=0.0)
        deviation = np.nanmax(np.abs(new[channel] - values), initial=0.0)
        floor = 1e-9 * scale
        assert new_error <= max(1.01 * old_error, floor), (channel, new_error, old_error)
        assert deviation <= max(2.0 * old_error, floor), (channel, deviation, old_error)
    assert np.abs(new["momentum_linear"]).max() < 1e-8
