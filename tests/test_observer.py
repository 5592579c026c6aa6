"""The discrete disturbance observer (eqs. (49)(50)) on a floating body with known forcing."""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.coop.observer import DisturbanceObserver, ObserverError, nominal_share_inertia

MASS, INERTIA = 1200.0, np.diag([1200.0, 1200.0, 2400.0])  # the 4.0 m object of exp. 5.3.2
T1, TF = 0.001, 1.0


def free_body_twists(wrench: np.ndarray, share: float, steps: int) -> np.ndarray:
    """Exact twists of the share A_h·body under a constant wrench (no rotation-induced terms).

    The body starts at rest, so the angular velocity stays along the wrench's
    torque axis for a principal-axis torque; the share obeys H̄ ξ̇ = f.
    """
    nominal = nominal_share_inertia(np.full(6, share), MASS, INERTIA)
    acceleration = np.linalg.solve(nominal, wrench)
    return np.outer(np.arange(steps + 1) * T1, acceleration)


def run_observer(wrench, share=0.33, seconds=5.0, predicted=None):
    steps = round(seconds / T1)
    twists = free_body_twists(wrench, share, steps)
    observer = DisturbanceObserver(nominal_share_inertia(np.full(6, share), MASS, INERTIA), T1, TF)
    predicted = np.zeros(6) if predicted is None else predicted
    return np.array(
        [observer.update(twists[k], twists[k - 1], predicted) for k in range(1, steps + 1)]
    )


def test_a_constant_wrench_is_estimated_with_a_first_order_lag():
    wrench = np.array([30.0, -20.0, 0.0, 0.0, 0.0, 15.0])
    estimates = run_observer(wrench)
    at_tf = estimates[round(TF / T1) - 1]
    # 1 − e^{−1} = 63.2 % after T_f (exact for the discrete filter: 1 − a^k, a^k = e^{−1}).
    assert at_tf == pytest.approx((1 - np.exp(-1.0)) * wrench, rel=1e-9, abs=1e-9)
    assert estimates[-1] == pytest.approx((1 - np.exp(-5.0)) * wrench, rel=1e-9, abs=1e-9)
    # Monotone approach, never overshooting.
    progress = estimates[:, 0] / wrench[0]
    assert np.all(np.diff(progress) > 0) and progress.max() < 1.0


def test_what_the_model_predicts_is_not_counted_as_disturbance():
    """If the model predicts the whole acceleration, the estimate stays zero."""
    wrench = np.array([10.0, 0.0, 0.0, 0.0, 0.0, 5.0])
    nominal = nominal_share_inertia(np.full(6, 0.5), MASS, INERTIA)
    predicted = np.linalg.solve(nominal, wrench)
    estimates = run_observer(wrench, share=0.5, seconds=1.0, predicted=predicted)
    assert np.abs(estimates).max() < 1e-9


def test_rows_outside_a_planar_task_stay_zero():
    nominal = nominal_share_inertia(np.full(6, 1.0), MASS, INERTIA)
    observer = DisturbanceObserver(nominal, T1, TF, rows=(0, 1, 5))
    estimate = observer.update(np.ones(6) * T1, np.zeros(6), np.zeros(6))
    assert np.all(estimate[[2, 3, 4]] == 0.0) and np.all(estimate[[0, 1, 5]] != 0.0)


@pytest.mark.parametrize(("period", "constant"), [(0.0, 1.0), (1e-3, -1.0), (float("nan"), 1.0)])
def test_invalid_periods(period, constant):
    with pytest.raises(ObserverError, match="positive time"):
        DisturbanceObserver(np.eye(6), period, constant)


def test_nominal_share_inertia_is_the_share_of_the_body_inertia():
    nominal = nominal_share_inertia(np.full(6, 0.34), MASS, INERTIA)
    assert np.allclose(np.diag(nominal), 0.34 * np.r_[[MASS] * 3, np.diag(INERTIA)])
