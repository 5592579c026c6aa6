"""``ur5_satellite``: a UR5 on a 2000 kg satellite moves tool0 to a step target.

Measured (Pinocchio 4.1): start errors 0.339 m and 0.196 rad; after 20 s
|e_L| ≈ 9e-13 m and |e_A| ≈ 7e-14; μ = 1.17 throughout; peak |τ| 35 N·m
(joint 1); momentum components ≤ 1.3e-9; CoM drift 6e-12 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.sim import run_scenario

FINAL_POSITION_ERROR = 1e-6  # m
FINAL_ORIENTATION_ERROR = 1e-6  # -
MOMENTUM_BOUND = 1e-8  # kg·m/s and kg·m²/s
COM_BOUND = 1e-9  # m


@pytest.fixture(scope="module")
def run():
    return run_scenario("ur5_satellite")


def test_run_completes_with_a_real_move(run):
    assert run.complete
    assert run["time"][-1] == pytest.approx(20.0, abs=0.011)
    assert np.linalg.norm(run["position_error"][0]) > 0.3
    assert np.linalg.norm(run["orientation_error"][0]) > 0.15


def test_final_errors_small(run):
    assert np.linalg.norm(run["position_error"][-1]) < FINAL_POSITION_ERROR
    assert np.linalg.norm(run["orientation_error"][-1]) < FINAL_ORIENTATION_ERROR


def test_damping_margin_below_2(run):
    assert np.all(run["damping_margin"] < 2.0)


def test_momentum_conserved_and_com_still(run):
    assert np.max(np.abs(run["momentum_linear"])) <= MOMENTUM_BOUND
    assert np.max(np.abs(run["momentum_angular"])) <= MOMENTUM_BOUND
    drift = np.linalg.norm(run["center_of_mass"] - run["center_of_mass"][0], axis=1)
    assert np.max(drift) < COM_BOUND
