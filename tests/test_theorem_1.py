"""Theorem 1 on robot A (n = 6): the paper's gains, its start error, the discrete model (7).

The conditions (20)–(21) are read from the record (:mod:`gjmctl.stability`); W is recomputed
from the recorded state with the robot's own H* and the pose errors' definitions, so the
monotone W is not the law checking itself.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.sim.spec import parse_scenario
from gjmctl.stability import theorem_1_check
from gjmctl.trajectory import StationaryTarget

BASIC = (gjmctl.sim.spec.bundled_scenarios()["sixdof_basic"]).read_text(encoding="utf-8")
START = np.array([-0.5, -1.0, 2.0, 0.0, 0.5707963267948966, 0.0])  # sixdof_basic's [initial]
KL, KA = 150.0, 150.0  # the paper's k_L, k_A (Table 2), as in sixdof_basic


def discrete_model_text(saturated: bool, duration: float) -> str:
    """sixdof_basic on the discrete model (7), with or without the saturations (34)(35)."""
    text = BASIC.replace('plant = "torque"', 'plant = "discrete_model"')
    text = text.replace("duration = 40.0", f"duration = {duration}")
    return text if saturated else text.replace("eL_max = 0.2\neA_max = 0.2\n", "")


@pytest.fixture(scope="module")
def unsaturated() -> gjmctl.RunRecord:
    return gjmctl.run_scenario(parse_scenario(discrete_model_text(False, 40.0)))


def lyapunov_from_state(record: gjmctl.RunRecord, k: int) -> float:
    """W(k) of (22) from the recorded q, v and rotations: k_L‖e_L‖² + ½k_A‖E_A‖² + θ̇ᵀH*θ̇."""
    robot = gjmctl.load_robot("sixdof")
    state = robot.state_from_qv(record["q"][k], record["v"][k])
    e_l = record["target_position"][k] - record["frame_position"][k]
    e_big = (record["target_rotation"][k] - record["frame_rotation"][k]).T.reshape(-1)  # (13)
    rates = record["theta_dot"][k]
    return KL * e_l @ e_l + 0.5 * KA * e_big @ e_big + rates @ robot.reduced_inertia(state) @ rates


def test_w_never_rises_on_robot_a_without_saturation(unsaturated):
    """ΔW(k) ≤ 0 (32) at every step from 3.3 m and 1 rad, and the rest at the target is reached.

    Measured: max ΔW = −2.2e-10 J (W from 1795.8 J to 4e-8 J in 40 s); the bound allows the
    rounding of W's largest term, 1e-12 · W(0). The proof's H*(k) ≈ H*(k−1) does not show.
    """
    check = theorem_1_check(unsaturated)
    lyapunov = unsaturated["lyapunov"]
    assert check.largest_increase <= 1e-12 * lyapunov[0]
    assert lyapunov[-1] < 1e-9 * lyapunov[0]
    assert np.linalg.norm(unsaturated["position_error"][-1]) < 1e-4  # measured 1.6e-5 m


def test_the_conditions_hold_along_the_motion_and_w_is_what_the_state_gives(unsaturated):
    """(20): σ_min(J*) stays ≥ 0.3 (measured 0.39); (21): tr(A_EᵀA_T) = 1 + 2cos φ > −1, with φ
    from Pinocchio's log on SO(3); W(k) recomputed from the state within 1e-9 of W(0)."""
    check = theorem_1_check(unsaturated)
    assert check.conditions_hold.all()
    assert check.rank_margin.min() > 0.3
    relative = np.einsum(
        "kji,kjl->kil", unsaturated["frame_rotation"], unsaturated["target_rotation"]
    )
    angles = np.array([np.linalg.norm(pin.log3(rotation)) for rotation in relative])
    np.testing.assert_allclose(check.rotation_trace, 1.0 + 2.0 * np.cos(angles), atol=1e-12)
    assert angles[0] == pytest.approx(1.0, abs=1e-3)  # the start's 1 rad
    lyapunov = unsaturated["lyapunov"]
    for k in (0, 1, 50, 400, len(lyapunov) - 1):
        assert lyapunov_from_state(unsaturated, k) == pytest.approx(
            lyapunov[k], abs=1e-9 * lyapunov[0]
        )


def test_w_never_rises_with_the_saturated_errors():
    """With (34)(35) (e_Lmax = e_Amax = 0.2) the proof does not apply; measured, W still falls
    at every step: max ΔW = −1.6e-6 J, W from 1795.8 J to 3e-4 J in 40 s."""
    record = gjmctl.run_scenario(parse_scenario(discrete_model_text(True, 40.0)))
    check = theorem_1_check(record)
    assert check.conditions_hold.all()
    assert check.largest_increase <= 1e-12 * record["lyapunov"][0]
    assert record["lyapunov"][-1] < 1e-6 * record["lyapunov"][0]


def test_a_hand_turned_by_pi_never_moves_and_w_stays_above_zero():
    """φ = π, e_L = 0, at rest: e_A (16) is 0 although A_E ≠ A_T, so τ_d = 0, nothing moves,
    and W stays ½ k_A ‖E_A‖² = 4 k_A = 600 J: condition (21) fails and the target is never
    reached. A_T = A_E diag(−1, −1, 1) is exact in floating point, so e_A is exactly 0."""
    setup = gjmctl.build(parse_scenario(discrete_model_text(False, 10.0)))
    pose = gjmctl.load_robot("sixdof").state(START).frame_pose
    turned = StationaryTarget(pose.rotation @ np.diag([-1.0, -1.0, 1.0]), pose.position)
    record = gjmctl.run(dataclasses.replace(setup, trajectory=turned))
    check = theorem_1_check(record)
    assert record.complete
    assert not check.conditions_hold.any()
    np.testing.assert_allclose(check.rotation_trace, -1.0, atol=1e-15)
    assert np.abs(record["orientation_error"]).max() == 0.0
    assert np.abs(record["torque_command"]).max() == 0.0
    np.testing.assert_allclose(record["lyapunov"], 4.0 * KA, rtol=1e-15)
