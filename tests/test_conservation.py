"""The conservation monitor (gjmctl.sim.conservation): a run that drifts stops, as it should.

* ``gjmctl run coop_singular`` with ``integrator = "fixed"`` (its 10 ms step, too coarse for
  the limp robot's motion: 6.1e-5 kg·m/s by 15 s) exits 1 with one ``gjmctl: error:`` line
  naming the drift and keeps the partial record, marked incomplete, whose status names it.
  The record is checked independently of the monitor: its momentum drift at its last row
  exceeds 1e-10 of √(2 M T_max) (M summed from the model's bodies, T_max from the rows) and
  1e-8, and no earlier row does (the record ends at the first drift). Both routes stop
  there, in the same words.
* The default (error-controlled) plant runs the same scenario complete, its drift within
  1e-8 (measured 5.5e-10 kg·m/s, 3.1e-9 kg·m²/s).
* ``coop_singular`` to 40 s: complete, its momentum within 1e-11 of its own scale (measured
  2.4e-8 kg·m/s, 2.4e-13 of √(2 M T_max) = 9.9e4 kg·m/s, and at most 1.0e-12 of the scale
  so far, ``meta["conservation"]``; what is left is rounding — tolerances 1e-14 and 2e-15
  leave 3.7e-8 and 3.9e-8 kg·m²/s as well — while the fixed 10 ms step drifts by 254 kg·m/s).
* The energy identity catches what momentum cannot: a plant that applies 1.001 τ while the
  record says τ conserves momentum (the torques are internal) but breaks ΔT = Σ τᵀΔθ.
* The monitor on synthetic rows: a drift put into row 123 is found at row 123, whichever
  block it falls in, and only once a block is complete or the check is forced.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import gjmctl
from gjmctl.plant import TorquePlant
from gjmctl.record import Recorder
from gjmctl.sim import build, load_scenario
from gjmctl.sim.conservation import BLOCK, ConservationMonitor, Scales

#: The monitor's default bound, relative to the run's scale (docs/theory.md#conservation-monitor).
DRIFT = 1e-10
#: Drifts below this never count [kg·m/s, kg·m²/s, J].
FLOOR = 1e-8


def _drift(record: gjmctl.RunRecord) -> np.ndarray:
    """|P(k) − P(0)|∞ at every row [kg·m/s]."""
    momentum = record["momentum_linear"]
    return np.abs(momentum - momentum[0]).max(axis=1)


def _mass(name: str) -> float:
    """The system's mass, summed over its model's bodies [kg]."""
    model = build(load_scenario(name)).plant.system.model
    return float(sum(inertia.mass for inertia in model.inertias))


def test_a_coarse_fixed_step_stops_gjmctl_run_with_the_drift_named(tmp_path) -> None:
    output = tmp_path / "fixed.npz"
    done = subprocess.run(
        [
            *(sys.executable, "-m", "gjmctl", "run", "coop_singular", "-q", "-o", str(output)),
            *("--set", 'simulation.integrator="fixed"'),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 1, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gjmctl: error: coop_singular: conservation")
    assert "momentum drifted by" in lines[0] and str(output) in lines[0]
    record = gjmctl.load_run(output)
    assert not record.complete and record.meta["status"].startswith("conservation failed at")
    assert "momentum drifted by" in record.meta["status"]
    assert 10 < record.steps < 1501  # stopped part-way
    drift = _drift(record)
    peak = np.maximum.accumulate(record["kinetic_energy"])
    scale = np.sqrt(2.0 * _mass("coop_singular") * peak)
    over = (drift > DRIFT * scale) & (drift > FLOOR)
    assert over[-1] and not over[:-1].any()  # the record ends at the first drift


def test_both_routes_stop_a_drifting_run_alike() -> None:
    stops = []
    for route in ("compiled", "python"):
        overrides = {"simulation.integrator": "fixed", "simulation.route": route}
        with pytest.raises(gjmctl.DivergenceError) as stopped:
            gjmctl.run(build(load_scenario("coop_singular").with_overrides(overrides)))
        stops.append((str(stopped.value).split(" by ")[0], stopped.value.record.steps))
    assert stops[0] == stops[1]


def test_the_default_plant_runs_coop_singular_within_1e_8() -> None:
    record = gjmctl.run_scenario("coop_singular")
    assert record.complete
    for channel in ("momentum_linear", "momentum_angular"):
        assert np.abs(record[channel] - record[channel][0]).max() < FLOOR, channel
    steps = record.meta["plant_steps"]
    assert steps["accepted"] > 1500 and steps["gave_up"] == 0  # it did subdivide


def test_coop_singular_to_40_s_conserves_to_its_own_scale() -> None:
    """To its own scale (1e-11), and within the issue's 1e-8 kg·m/s and kg·m²/s absolute:
    the limp robot reaches 27 rad/s; 433 000 steps at the scenario's 1e-14, their sums
    compensated (measured 2.2e-9, 2.0e-9; at the default 1e-13 the steps' error leaves 2e-8)."""
    record = gjmctl.run_scenario("coop_singular", simulation__duration=40.0)
    assert record.complete and record.steps == 4001
    scale = np.sqrt(2.0 * _mass("coop_singular") * record["kinetic_energy"].max())
    assert _drift(record).max() < 1e-11 * scale
    assert record.meta["conservation"]["momentum"]["relative"] < 1e-11
    for name in ("momentum_linear", "momentum_angular"):
        assert np.abs(record[name] - record[name][0]).max() < 1e-8


class OverdrivenPlant(TorquePlant):
    """Applies 1.001 τ while the loop records τ: internal torques, so momentum is kept."""

    def advance(self, state, torque, duration):
        return super().advance(state, 1.001 * torque, duration)


def test_the_energy_identity_sees_torque_the_record_does_not_show() -> None:
    setup = build(load_scenario("sixdof_basic").with_overrides({"simulation.duration": 2.0}))
    plant = setup.plant
    overdriven = OverdrivenPlant(plant.robot, plant.max_step, plant.tolerance, plant.adaptive)
    setup = dataclasses.replace(setup, plant=overdriven)
    with pytest.raises(gjmctl.DivergenceError, match="energy identity drifted") as stopped:
        gjmctl.run(setup)
    record = stopped.value.record
    assert not record.complete
    assert _drift(record).max() < FLOOR  # momentum alone would not have told


def _rows(steps: int, jump_at: int | None) -> Recorder:
    """Synthetic rows: a steady energy of 1 J, momentum zero, jumping by 1 at ``jump_at``."""
    recorder = Recorder({}, capacity=steps)
    for k in range(steps):
        linear = np.zeros(3)
        if jump_at is not None and k >= jump_at:
            linear[1] = 1.0
        recorder.append(
            time=0.01 * k,
            q=np.zeros(8),
            torque_applied=np.zeros(1),
            momentum_linear=linear,
            momentum_angular=np.zeros(3),
            center_of_mass=np.zeros(3),
            kinetic_energy=1.0,
        )
    return recorder


@pytest.mark.parametrize("jump_at", [1, 49, 50, 123, 199])
def test_the_monitor_finds_the_first_row_that_drifted(jump_at: int) -> None:
    recorder = _rows(200, jump_at)
    monitor = ConservationMonitor(
        recorder, Scales(mass=2.0, gyration=1.0), DRIFT, np.zeros(6), np.array([7]), "hint"
    )
    found = None
    for rows in range(1, 201):
        found = monitor.check(rows, force=rows == 200)
        if found is not None:
            assert rows - 1 >= jump_at and (rows % BLOCK == 0 or rows == 200)
            break
    assert found is not None and found[0] == jump_at
    assert found[1].startswith("momentum drifted by 1 kg·m/s") and found[1].endswith(": hint")


def test_steady_rows_never_trip_the_monitor() -> None:
    recorder = _rows(200, None)
    monitor = ConservationMonitor(
        recorder, Scales(mass=2.0, gyration=1.0), DRIFT, np.zeros(6), np.array([7]), "hint"
    )
    assert all(monitor.check(rows, force=rows == 200) is None for rows in range(1, 201))
    assert monitor.meta()["momentum"] == {"drift": 0.0, "relative": 0.0}
