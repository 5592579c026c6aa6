"""Singularity pair (§inverse-law): one path from a singular configuration of the GJM.

``singularity_transpose`` and ``singularity_inverse`` start robot B (planar3,
task x, y, yaw of the disc centre) at a root of det J* (σ_min(J*) ≈ 2e-16) and
move the disc centre 3.88 m along a straight line to a bent pose. The transpose
law (18) needs no inverse and reaches the target with bounded torque; the
inverse-GJM baseline's command is ~|a|/σ_min and the run stops with
DivergenceError at its second step; its damped-least-squares variant stays
bounded but tracks worse than the transpose law.

Measured (Pinocchio 4.1): transpose peak |τ| ≈ 1.0e3 N·m, final |e_L| ≈ 1.3e-5 m,
|e_A| ≈ 1.5e-5, σ_min from 2e-16 to 0.18 at the end; inverse peak |τ| ≈ 1.9e13 N·m
before stopping; damped (λ = 0.05) peak |τ| ≈ 3.2e2 N·m, peak |e_L| 0.108 m
against the transpose law's 0.073 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.exceptions import DivergenceError, GjmctlError
from gjmctl.sim import run_scenario

TRANSPOSE_TORQUE_BOUND = 2.0e3  # N·m, peak |τ| of the transpose law
FINAL_POSITION_ERROR = 1e-4  # m
FINAL_ORIENTATION_ERROR = 1e-4  # -


@pytest.fixture(scope="module")
def transpose_run():
    return run_scenario("singularity_transpose")


@pytest.fixture(scope="module")
def inverse_failure():
    with pytest.raises(DivergenceError) as info:
        run_scenario("singularity_inverse")
    return info.value


def peak_torque(record) -> float:
    return float(np.max(np.abs(record["torque_command"])))


def test_path_starts_at_a_singular_configuration(transpose_run):
    sigma = transpose_run["gjm_min_singular"][:, 0]
    det = transpose_run["gjm_determinant"][:, 0]
    assert sigma[0] < 1e-12
    assert abs(det[0]) < 1e-12
    # away from it at the end: σ_min is at least 1e11 times its start value
    assert sigma[-1] > 0.1
    assert sigma[-1] > 1e11 * sigma[0]


def test_transpose_law_is_bounded_and_reaches_the_target(transpose_run):
    assert transpose_run.complete
    assert peak_torque(transpose_run) < TRANSPOSE_TORQUE_BOUND
    assert np.linalg.norm(transpose_run["position_error"][-1]) < FINAL_POSITION_ERROR
    assert np.linalg.norm(transpose_run["orientation_error"][-1]) < FINAL_ORIENTATION_ERROR
    assert np.max(transpose_run["damping_margin"]) < 2.0


def test_inverse_law_command_explodes_at_the_singular_point(transpose_run, inverse_failure):
    assert isinstance(inverse_failure, GjmctlError)
    partial = inverse_failure.record
    assert not partial.complete
    # stops within the first few steps, while still at the singular configuration
    assert partial.steps <= 5
    assert np.max(partial["gjm_min_singular"][:, 0]) < 1e-6
    # the command is ~|a|/σ_min: billions of times the transpose law's peak
    assert peak_torque(partial) > 1e9 * peak_torque(transpose_run)


def test_damped_inverse_is_bounded_but_loses_accuracy(transpose_run):
    damped = run_scenario("singularity_inverse", controller__damping=0.05)
    assert damped.complete
    assert peak_torque(damped) < TRANSPOSE_TORQUE_BOUND
    peak_error = np.max(np.linalg.norm(damped["position_error"], axis=1))
    transpose_peak_error = np.max(np.linalg.norm(transpose_run["position_error"], axis=1))
    assert peak_error > 1.3 * transpose_peak_error
