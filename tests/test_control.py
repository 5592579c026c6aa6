"""Tests of gjmctl.control: laws (18), (38), (40), the inverse baseline and μ (§damping-margin).

Each law is compared with an independent re-computation written here from J*,
H*, c* and the frame pose (NumPy only, no gjmctl.pose_error), to 1e-12
relative (a handful of floating-point operations on O(1e3) numbers).
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_states, relative_error, robot_named

from gjmctl.control import (
    Controller,
    ControlOutput,
    InverseLaw,
    Target,
    TrackingLaw,
    TransposeLaw,
    TwoRateConverter,
    split_task,
    task_error,
)
from gjmctl.exceptions import ControllerError, GainError, GjmctlError

#: Relative tolerance of a law against its re-computation in this file.
LAW_TOLERANCE = 1e-12
#: States per robot in the law tests (kept small: the tests must stay fast).
COUNT = 12
#: Paper's gains of experiment 3.1 (§experiments).
SIXDOF_GAINS = {
    "kL": 150.0,
    "kA": 150.0,
    "KL": np.diag([300.0, 150.0, 600.0]),
    "KA": np.diag([10.0, 10.0, 50.0]),
}
#: Case 1 gains of experiment 4.1.
PLANAR_GAINS = {"kL": 5e4, "kA": 5e4, "KL": np.diag([5e3, 5e3]), "KA": 5e3}


def gains_for(name: str) -> dict:
    return SIXDOF_GAINS if name == "sixdof" else PLANAR_GAINS


def random_target(rng: np.random.Generator, state, spread: float = 1.0) -> Target:
    """A target near the frame: position within ±spread m, rotation up to ~spread rad away."""
    pose = state.frame_pose
    rotation = pose.rotation @ pin.exp3(rng.uniform(-spread, spread, 3) / np.sqrt(3))
    return Target(
        rotation,
        pose.position + rng.uniform(-spread, spread, 3),
        rng.uniform(-0.3, 0.3, 3),
        rng.uniform(-0.2, 0.2, 3),
    )


def random_spd(rng: np.random.Generator, size: int, scale: float) -> np.ndarray:
    factor = rng.normal(size=(size, size))
    return scale * (factor @ factor.T + np.eye(size))


def eq18(state, target, rows, kL, kA, KL, KA, eL_max=np.inf, eA_max=np.inf) -> np.ndarray:
    """Law (18) with saturations (34)(35), written out from the equations."""
    rotation, position = state.frame_pose
    e_L = target.position - position
    E_A = np.concatenate([target.rotation[:, i] - rotation[:, i] for i in range(3)])
    e_A = 0.5 * sum(np.cross(rotation[:, i], target.rotation[:, i]) for i in range(3))
    if np.linalg.norm(E_A) > np.sqrt(2) * eA_max:
        e_A = np.sqrt(2) * eA_max * e_A / np.linalg.norm(E_A)
    lin = [i for i, r in enumerate(rows) if r < 3]
    ang = [i for i, r in enumerate(rows) if r >= 3]
    e_L = e_L[[rows[i] for i in lin]]
    if np.linalg.norm(e_L) > eL_max:
        e_L = e_L * eL_max / np.linalg.norm(e_L)
    e_A = e_A[[rows[i] - 3 for i in ang]]
    J_L, J_A = state.gjm[lin], state.gjm[ang]
    v_E, w_E = J_L @ state.theta_dot, J_A @ state.theta_dot
    return J_L.T @ (kL * e_L - KL @ v_E) + J_A.T @ (kA * e_A - KA @ w_E)


def eq22(state, target, rows, kL, kA) -> float:
    rotation, position = state.frame_pose
    e_L = (target.position - position)[[r for r in rows if r < 3]]
    E_A = (target.rotation - rotation).T.ravel()
    H = state.reduced_inertia
    return kL * e_L @ e_L + 0.5 * kA * E_A @ E_A + state.theta_dot @ H @ state.theta_dot


# --- law (18) --------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["sixdof", "planar3"])
@pytest.mark.parametrize("limits", [(np.inf, np.inf), (0.2, 0.2), (0.5, 0.05)])
def test_transpose_law_equals_eq18(name, limits):
    robot = robot_named(name)
    rng = np.random.default_rng(3)
    nL, nA = (3, 3) if name == "sixdof" else (2, 1)
    for _, state in random_states(robot, seed=11, count=COUNT):
        gains = {
            "kL": rng.uniform(10, 1e3),
            "kA": rng.uniform(10, 1e3),
            "KL": random_spd(rng, nL, 100.0),
            "KA": random_spd(rng, nA, 10.0),
        }
        law = TransposeLaw(robot, **gains, eL_max=limits[0], eA_max=limits[1])
        target = random_target(rng, state)
        output = law.command(state, target)
        assert isinstance(output, ControlOutput)
        expected = eq18(state, target, robot.rows, *gains.values(), *limits)
        assert relative_error(output.torque, expected) < LAW_TOLERANCE
        W = eq22(state, target, robot.rows, gains["kL"], gains["kA"])
        assert abs(output.lyapunov - W) <= LAW_TOLERANCE * W
        assert relative_error(output.error.position, target.position - state.frame_pose[1]) == 0


def test_planar_task_uses_its_rows():
    """Planar (0, 1, 5): linear axes x, y; angular axis z; J_L* = rows 0-1, J_A* = row 2."""
    split = split_task((0, 1, 5))
    assert split.linear_rows == (0, 1) and split.linear_axes == (0, 1)
    assert split.angular_rows == (2,) and split.angular_axes == (2,)
    law = TransposeLaw(robot_named("planar3"), **PLANAR_GAINS)
    assert law.gains.linear_damping.shape == (2, 2)
    assert law.gains.angular_damping.shape == (1, 1)


def test_damping_uses_measured_twist():
    """At zero error the law is pure damping −J*ᵀ diag(K_L, K_A) ξ_E with ξ_E = frame_twist rows."""
    robot = robot_named("sixdof")
    law = TransposeLaw(robot, **SIXDOF_GAINS)
    for _, state in random_states(robot, seed=5, count=4):
        rotation, position = state.frame_pose
        zero = np.zeros(3)
        output = law.command(state, Target(rotation, position, zero, zero))
        K = np.zeros((6, 6))
        K[:3, :3], K[3:, 3:] = SIXDOF_GAINS["KL"], SIXDOF_GAINS["KA"]
        expected = -state.gjm.T @ K @ state.frame_twist
        assert relative_error(output.torque, expected) < 1e-9  # frame_twist vs J*θ̇: ~1e-12


@pytest.mark.parametrize("name", ["sixdof", "planar3"])
def test_saturations_bound_the_error_terms(name):
    robot = robot_named(name)
    split = split_task(robot.rows)
    rng = np.random.default_rng(8)
    eL_max, eA_max = 0.2, 0.1
    saturated = 0
    for _, state in random_states(robot, seed=2, count=COUNT):
        target = random_target(rng, state, spread=3.0)
        errors = task_error(state, target, split, eL_max, eA_max)
        assert np.linalg.norm(errors.linear) <= eL_max * (1 + 1e-14)
        # ‖e_A‖ ≤ ‖E_A‖/√2 (E_XᵀE_X = 2E), so (35) bounds ‖ē_A‖ by e_Amax.
        assert np.linalg.norm(errors.angular) <= eA_max * (1 + 1e-14)
        saturated += np.linalg.norm(errors.linear) > 0.999 * eL_max
        # Direction kept: ē_L is a positive multiple of the task part of e_L.
        raw = errors.error.position[list(split.linear_axes)]
        assert np.allclose(np.cross(np.append(raw, 0)[:3], np.append(errors.linear, 0)[:3]), 0)
    assert saturated > COUNT // 2  # the bound was exercised


def test_saturation_inactive_below_the_limits():
    robot = robot_named("sixdof")
    rng = np.random.default_rng(1)
    plain = TransposeLaw(robot, **SIXDOF_GAINS)
    limited = TransposeLaw(robot, **SIXDOF_GAINS, eL_max=10.0, eA_max=10.0)
    for _, state in random_states(robot, seed=4, count=4):
        target = random_target(rng, state, spread=0.5)
        assert np.array_equal(
            plain.command(state, target).torque, limited.command(state, target).torque
        )


# --- gain validation -------------------------------------------------------------------------

BAD_GAINS = [
    ("kL", -1.0, "kL"),
    ("kL", 0.0, "kL"),
    ("kA", float("nan"), "kA"),
    ("kA", float("inf"), "kA"),
    ("KL", np.array([[300.0, 10.0, 0.0], [0.0, 150.0, 0.0], [0.0, 0.0, 600.0]]), "symmetric"),
    ("KL", np.diag([300.0, -1.0, 600.0]), "positive definite"),
    ("KL", -5.0, "positive definite"),
    ("KA", np.eye(2), "3x3"),
    ("KA", [1.0, 2.0], "length 3"),
    ("KA", "big", "KA"),
    ("eL_max", 0.0, "eL_max"),
    ("eA_max", -0.2, "eA_max"),
]


@pytest.mark.parametrize(("gain", "value", "expected"), BAD_GAINS)
def test_bad_gain_raises_naming_it(gain, value, expected):
    kwargs = dict(SIXDOF_GAINS) | {gain: value}
    with pytest.raises(GainError, match=gain) as info:
        TransposeLaw(robot_named("sixdof"), **kwargs)
    assert isinstance(info.value, GjmctlError) and isinstance(info.value, ValueError)
    assert expected in str(info.value)


def test_planar_gain_sizes():
    robot = robot_named("planar3")
    TransposeLaw(robot, 1.0, 1.0, [2.0, 3.0], 4.0)  # diagonal and scalar accepted
    TransposeLaw(robot, 1.0, 1.0, np.eye(2), np.eye(1))
    with pytest.raises(GainError, match=r"KL.*2x2"):
        TransposeLaw(robot, 1.0, 1.0, np.eye(3), 1.0)
    with pytest.raises(GainError, match=r"KA.*length 1"):
        TransposeLaw(robot, 1.0, 1.0, 1.0, [1.0, 1.0, 1.0])


@pytest.mark.parametrize(
    ("gain", "value"),
    [
        ("alphaL", -0.1),
        ("alphaA", float("nan")),
        ("gammaL", 1.0),
        ("gammaA", -0.01),
        ("v_max", -1.0),
    ],
)
def test_bad_tracking_parameter_raises_naming_it(gain, value):
    kwargs = dict(PLANAR_GAINS) | {
        "alphaL": 0.8,
        "alphaA": 0.8,
        "gammaL": 0.3,
        "gammaA": 0.3,
        "v_max": 0.3,
        "w_max": 0.0,
    }
    kwargs[gain] = value
    with pytest.raises(GainError, match=gain):
        TrackingLaw(robot_named("planar3"), **kwargs)


# --- law (38) --------------------------------------------------------------------------------


def tracking(robot, alpha=0.8, gamma=0.3, v_max=0.3, w_max=0.2, **limits) -> TrackingLaw:
    return TrackingLaw(
        robot, **gains_for(robot.name), alphaL=alpha, alphaA=alpha, gammaL=gamma, gammaA=gamma,
        v_max=v_max, w_max=w_max, **limits,
    )  # fmt: skip


@pytest.mark.parametrize("name", ["sixdof", "planar3"])
def test_tracking_reduces_to_basic_law(name):
    robot = robot_named(name)
    basic = TransposeLaw(robot, **gains_for(name), eL_max=0.3, eA_max=0.3)
    plain = tracking(robot, alpha=0.0, gamma=0.0, eL_max=0.3, eA_max=0.3)
    scheduled = tracking(robot, alpha=2.0, gamma=0.5, eL_max=0.3, eA_max=0.3)
    rng = np.random.default_rng(9)
    for _, state in random_states(robot, seed=6, count=6):
        moving = random_target(rng, state)
        still = moving._replace(linear_velocity=np.zeros(3), angular_velocity=np.zeros(3))
        expected = basic.command(state, moving)
        assert np.array_equal(plain.command(state, moving).torque, expected.torque)
        assert plain.command(state, moving).lyapunov == expected.lyapunov
        assert np.array_equal(
            scheduled.command(state, still).torque, basic.command(state, still).torque
        )


def test_tracking_speed_ratios_and_gains():
    robot = robot_named("planar3")
    law = tracking(robot, alpha=0.8, gamma=0.3, v_max=0.3, w_max=0.2)
    state = robot.state(np.array([0.3, 0.5, -0.4]), np.array([0.1, -0.2, 0.05]))
    rotation, position = state.frame_pose
    target = Target(rotation, position + 0.1, np.array([0.09, -0.12, 0.0]), np.array([0, 0, 0.05]))
    rho = law.speed_ratios(target)
    assert rho.linear == pytest.approx(0.15 / 0.3, rel=1e-15)
    assert rho.angular == pytest.approx(0.05 / 0.2, rel=1e-15)
    same = TransposeLaw(
        robot,
        kL=5e4 * (1 + 0.8 * 0.5),
        kA=5e4 * (1 + 0.8 * 0.25),
        KL=np.diag([5e3, 5e3]) * (1 - 0.3 * 0.5),
        KA=5e3 * (1 - 0.3 * 0.25),
    )
    assert (
        relative_error(law.command(state, target).torque, same.command(state, target).torque)
        < 1e-14
    )
    assert law.damping_margin(state, 0.01, target) == pytest.approx(
        same.damping_margin(state, 0.01)
    )
    # ω_dmax = 0: ρ_A = 0 whatever ω_d; a desired speed above the maximum is clipped to ρ = 1.
    still = tracking(robot, v_max=0.1, w_max=0.0)
    assert still.speed_ratios(target) == (1.0, 0.0)


# --- damping margin (§damping-margin) --------------------------------------------------------


@pytest.mark.parametrize("name", ["sixdof", "planar3"])
def test_damping_margin_equals_numpy_eigenvalue(name):
    robot = robot_named(name)
    law = TransposeLaw(robot, **gains_for(name))
    split = split_task(robot.rows)
    K = split.block_diag(law.gains.linear_damping, law.gains.angular_damping)
    for _, state in random_states(robot, seed=12, count=COUNT):
        J, H = state.gjm, state.reduced_inertia
        product = np.linalg.inv(H) @ J.T @ K @ J
        expected = 0.01 * np.linalg.eigvals(product).real.max()
        assert law.damping_margin(state, 0.01) == pytest.approx(expected, rel=1e-10)
    with pytest.raises(GainError, match="period"):
        law.damping_margin(state, 0.0)


# --- two-rate conversion (40) ----------------------------------------------------------------


def test_two_rate_equals_eq40():
    robot = robot_named("planar3")
    converter = TwoRateConverter(tracking(robot), period=0.01, fast_period=0.001)
    assert converter.substeps == 10
    rng = np.random.default_rng(4)
    states = [state for _, state in random_states(robot, seed=21, count=4)]
    output = converter.command(states[0], random_target(rng, states[0]))
    assert np.array_equal(converter.torque, output.torque)
    H_k = states[0].reduced_inertia
    for measured in states[1:]:  # the states at later T1 instants k1 − 1
        expected = measured.theta_dot - 0.001 * np.linalg.inv(H_k) @ (
            measured.reduced_bias - output.torque
        )
        assert relative_error(converter.rate_command(measured), expected) < 1e-12


@pytest.mark.parametrize(
    ("period", "fast"), [(0.01, 0.003), (0.01, 0.02), (0.01, 0.0), (-1.0, 0.1)]
)
def test_two_rate_rejects_bad_periods(period, fast):
    law = TransposeLaw(robot_named("planar3"), **PLANAR_GAINS)
    with pytest.raises(GainError, match="period"):
        TwoRateConverter(law, period, fast)


def test_two_rate_needs_a_hold_first():
    robot = robot_named("planar3")
    converter = TwoRateConverter(TransposeLaw(robot, **PLANAR_GAINS), 0.01, 0.0025)
    assert converter.substeps == 4
    with pytest.raises(ControllerError, match="held torque"):
        converter.rate_command(robot.state(np.zeros(3)))


# --- the inverse baseline (§inverse-law) -----------------------------------------------------

INVERSE_GAINS = {"kL": 4.0, "kA": 4.0, "KL": 4.0, "KA": 4.0}


def test_inverse_law_equals_computed_torque():
    robot = robot_named("sixdof")
    law = InverseLaw(robot, kL=4.0, kA=9.0, KL=np.diag([4.0, 5.0, 6.0]), KA=6.0, eL_max=0.3)
    rng = np.random.default_rng(5)
    for _, state in random_states(robot, seed=3, count=6):
        target = random_target(rng, state)
        errors = task_error(state, target, law.split, 0.3, np.inf)
        xi = state.gjm @ state.theta_dot
        a = np.concatenate(
            [
                4.0 * errors.linear + np.diag([4.0, 5.0, 6.0]) @ (target.linear_velocity - xi[:3]),
                9.0 * errors.angular + 6.0 * (target.angular_velocity - xi[3:]),
            ]
        )
        expected = state.reduced_inertia @ np.linalg.inv(state.gjm) @ a + state.reduced_bias
        assert relative_error(law.command(state, target).torque, expected) < 1e-9  # cond(J*) ~1e2


def singular_angle(robot) -> float:
    """θ₂ of a dynamic singularity (det J* = 0) of planar3_arm at θ₁ = 0.3, θ₃ = 0, by bisection."""

    def det(theta2):
        return robot.state(np.array([0.3, theta2, 0.0])).singularity.determinant

    low, high = -0.2, 0.2
    assert det(low) < 0 < det(high)
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if det(middle) < 0 else (low, middle)
    return 0.5 * (low + high)


def test_inverse_law_grows_near_singularity_and_dls_stays_bounded():
    robot = robot_named("planar3_arm")
    theta2 = singular_angle(robot)
    assert abs(theta2) > 1e-3  # a dynamic singularity: not the kinematic θ₂ = 0
    undamped = InverseLaw(robot, **INVERSE_GAINS)
    damping = 0.05
    damped = InverseLaw(robot, **INVERSE_GAINS, damping=damping)
    transpose = TransposeLaw(robot, **PLANAR_GAINS)
    products, torques, bounded, misses = [], [], [], []
    for offset in (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5):
        state = robot.state(np.array([0.3, theta2 + offset, 0.0]))
        rotation, position = state.frame_pose
        target = Target(
            rotation @ pin.exp3(np.array([0, 0, 0.1])),
            position + np.array([0.2, 0.1, 0.0]),
            np.zeros(3),
            np.zeros(3),
        )
        sigma = state.singularity.smallest_singular_value
        torque = undamped.command(state, target).torque
        torques.append(np.linalg.norm(torque))
        products.append(sigma * torques[-1])
        dls = damped.command(state, target).torque
        a = damped.task_acceleration(state, target)
        H_norm = np.linalg.norm(state.reduced_inertia, 2)
        bounded.append(np.linalg.norm(dls) <= H_norm * np.linalg.norm(a) / (2 * damping))
        achieved = state.gjm @ np.linalg.solve(state.reduced_inertia, dls)  # c* = 0 at rest
        misses.append(np.linalg.norm(achieved - a) / np.linalg.norm(a))
        assert np.linalg.norm(transpose.command(state, target).torque) < 1e5
    # ‖τ‖ ∝ 1/σ_min: σ_min‖τ‖ settles to a constant while ‖τ‖ grows by ~10 per decade.
    assert all(b / a > 5.0 for a, b in itertools.pairwise(torques))  # ~10
    assert abs(products[-1] / products[-2] - 1) < 1e-3
    assert abs(products[-2] / products[-3] - 1) < 1e-2
    assert all(bounded)
    assert misses[0] < 0.01 and misses[-1] > 0.5  # accurate far away, not near


def test_inverse_law_validation():
    with pytest.raises(GainError, match="damping"):
        InverseLaw(robot_named("planar3_arm"), **INVERSE_GAINS, damping=-1.0)
    with pytest.raises(GainError, match="damping must be > 0"):
        InverseLaw(robot_named("planar3", task="spatial"), **INVERSE_GAINS)  # 6 rows, 3 joints
    law = InverseLaw(robot_named("planar3_arm"), **INVERSE_GAINS)
    assert law.damping_margin(robot_named("planar3_arm").state(np.zeros(3)), 0.01) == 0.04


def test_damping_margin_through_the_interface():
    robot = robot_named("planar3")
    law = TransposeLaw(robot, **PLANAR_GAINS)
    state = robot.state(np.array([0.5, 1.0, 0.5]))
    converter = TwoRateConverter(law, 0.01, 0.001)
    assert converter.damping_margin(state, 0.01) == law.damping_margin(state, 0.01)

    class Silent(Controller):
        def command(self, state, target):
            return ControlOutput(np.zeros(robot.n), None, 0.0)

    assert np.isnan(Silent().damping_margin(state, 0.01))
