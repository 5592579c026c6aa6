"""Joint damping −D θ̇ of the transpose laws (docs/theory.md#joint-damping).

A 7-DOF arm (example-robot-data's Panda on robot A's satellite body) has a
one-dimensional self-motion that J*ᵀK_dJ* does not damp; D does.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import gjmctl
from benchmarks.ring import ring_of_robots
from gjmctl.control import TrackingLaw, TransposeLaw
from gjmctl.control.task import task_error
from gjmctl.coop.control import DistributedLaw, measure
from gjmctl.exceptions import GainError, ScenarioError
from gjmctl.sim import run_scenario
from gjmctl.sim.build import DEFAULT_BASE
from gjmctl.sim.spec import parse_scenario
from gjmctl.trajectory import StationaryTarget, StraightLine
from tests.conftest import SIXDOF_SCENARIO

THETA = np.array([0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8])
#: Gains that suit the Panda at T = 0.01 s (μ = 0.30 at THETA without D).
GAINS = dict(kL=1.0, kA=1.0, KL=2.0, KA=0.2)


@functools.cache
def panda() -> gjmctl.Robot:
    return gjmctl.mount_arm("panda", DEFAULT_BASE)


def self_motion(state: gjmctl.State) -> np.ndarray:
    """The component of θ̇ in the null space of J*: (E − J*⁺J*) θ̇ [rad/s]."""
    gjm = state.gjm
    return state.theta_dot - np.linalg.pinv(gjm) @ (gjm @ state.theta_dot)


def self_motion_scenario(joint_damping: str = "", plant: str = "torque") -> str:
    """The Panda at rest at its target pose, its joints moving along ker J* at 0.5 rad/s."""
    start = panda().state(THETA)
    null = np.linalg.svd(start.gjm)[2][-1]  # J* is 6 × 7 of rank 6: ker J* is one line
    return f"""
[robot]
arm = "panda"
[initial]
theta = {THETA.tolist()}
theta_dot = {(0.5 * null).tolist()}
[target]
theta = {THETA.tolist()}
[controller]
law = "transpose"
kL = 1.0
kA = 1.0
KL = 2.0
KA = 0.2
{joint_damping}
[simulation]
period = 0.01
duration = 1.0
plant = "{plant}"
"""


def self_motion_ratio(record: gjmctl.RunRecord) -> float:
    """‖(E − J*⁺J*) θ̇‖ at the end of the run over its value at the start."""
    first, last = (panda().state_from_qv(record["q"][k], record["v"][k]) for k in (0, -1))
    return float(np.linalg.norm(self_motion(last)) / np.linalg.norm(self_motion(first)))


def test_self_motion_decays_with_joint_damping_and_not_without():
    """Held-torque plant, 1 s: the self-motion keeps 93 % of its size without D, 0.06 % with D.

    Without D only the part of θ̇ that leaves ker J* as the arm moves is
    damped; with d = 0.5 N·m·s/rad per joint the slowest damped mode has a
    time constant of about 0.1 s (10 of them in the run). Bounds: > 0.8 kept
    without, < 0.01 with — each an order of magnitude from the measured value.
    """
    undamped = run_scenario(parse_scenario(self_motion_scenario()))
    damped = run_scenario(parse_scenario(self_motion_scenario("joint_damping = 0.5")))
    assert self_motion_ratio(undamped) > 0.8
    assert self_motion_ratio(damped) < 0.01
    # Both hold the pose (the task error starts at zero): below 1 cm after 1 s.
    for record in (undamped, damped):
        assert np.linalg.norm(record["position_error"], axis=1).max() < 0.01


def test_theorem_1_with_joint_damping_on_the_discrete_model():
    """On model (7), (32) with D: ΔW(k) ≤ −2T θ̇(k)ᵀ D θ̇(k) at every step (§joint-damping).

    The other terms of (32) are ≤ 0, so D's dissipation alone bounds ΔW.
    Measured: ΔW is 1.05 to 2.5 times that bound; the allowance is rounding
    of W's largest term, 1e-12 · W(0). Without D, ΔW ≤ 0 still, and the
    self-motion keeps 93 % of its size (> 0.8 asked), with D 0.09 % (< 0.01).
    """
    period, d = 0.01, 0.5
    without = run_scenario(parse_scenario(self_motion_scenario(plant="discrete_model")))
    with_d = run_scenario(
        parse_scenario(self_motion_scenario(f"joint_damping = {d}", plant="discrete_model"))
    )
    rounding = 1e-12 * with_d["lyapunov"][0]
    assert np.diff(without["lyapunov"]).max() <= rounding
    # Row k holds θ̇(k), the rate the model solves for in step k, and W(k).
    dissipated = 2.0 * period * d * (with_d["theta_dot"][1:] ** 2).sum(axis=1)
    assert (np.diff(with_d["lyapunov"]) + dissipated).max() <= rounding
    assert self_motion_ratio(without) > 0.8
    assert self_motion_ratio(with_d) < 0.01


def numpy_margin(inertia: np.ndarray, gjm: np.ndarray, damping: np.ndarray, d: np.ndarray, T):
    """T λ_max(H⁻¹(JᵀK_dJ + D)) by NumPy's general eigenvalue solver (no Cholesky)."""
    return T * np.linalg.eigvals(np.linalg.solve(inertia, gjm.T @ damping @ gjm + d)).real.max()


def test_margin_with_joint_damping_equals_numpy():
    """μ with D = T λ_max(H*⁻¹(J*ᵀK_dJ* + D)): the compiled stacked route against NumPy.

    Tolerance 1e-10 relative: two eigenvalue solvers on a 7 × 7 problem of
    condition ~1e3 (H*'s diagonal runs from 0.007 to 2 kg·m²).
    """
    robot = panda()
    state = robot.state(THETA, np.zeros(7))
    d = np.array([1.0, 1.0, 1.0, 1.0, 0.05, 0.05, 0.01])
    law = TransposeLaw(robot, **GAINS, joint_damping=d)
    damping = law.task_gains(law.gains).damping
    expected = numpy_margin(state.reduced_inertia, state.gjm, damping, np.diag(d), 0.01)
    assert law.damping_margin(state, 0.01) == pytest.approx(expected, rel=1e-10)
    assert expected > 1.01 * TransposeLaw(robot, **GAINS).damping_margin(state, 0.01)  # D counts
    # The tracking law's scheduled damping K_d(k) with the same D.
    pose = state.frame_pose
    line = StraightLine(pose.position, pose.position + 0.3, pose.rotation, duration=2.0)
    tracking = TrackingLaw.for_trajectory(
        robot, line, **GAINS, alphaL=1, alphaA=1, gammaL=0.5, gammaA=0.5, joint_damping=d
    )
    target = line.target(1.0)
    scheduled = tracking.task_gains(tracking.gains_at(target)).damping
    expected = numpy_margin(state.reduced_inertia, state.gjm, scheduled, np.diag(d), 0.01)
    assert tracking.damping_margin(state, 0.01, target) == pytest.approx(expected, rel=1e-10)


def test_torque_equals_the_formula():
    """τ = J*ᵀ(K_e ē − K_d J*θ̇) − D θ̇, written out here; equal to rounding (1e-12 relative)."""
    robot = panda()
    rate = np.array([0.1, -0.2, 0.3, 0.1, -0.4, 0.5, 0.2])
    state = robot.state(THETA + 0.1, rate)
    target = StationaryTarget(
        np.eye(3), state.frame_pose.position + np.array([0.1, 0.0, -0.05])
    ).target(0)
    d = np.array([0.3, 0.2, 0.1, 0.4, 0.05, 0.02, 0.01])
    law = TransposeLaw(robot, **GAINS, eL_max=0.05, joint_damping=d)
    errors = task_error(state, target, law.split, law.eL_max, law.eA_max)
    gjm, gains = state.gjm, law.task_gains(law.gains)
    expected = gjm.T @ (gains.stiffness @ errors.task - gains.damping @ gjm @ rate) - d * rate
    torque = law.command(state, target).torque
    np.testing.assert_allclose(torque, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_array_equal(law.joint_damping, np.diag(d))
    # Off: the attribute is zeros and the torque is law (18)'s, bit for bit.
    off = TransposeLaw(robot, **GAINS, eL_max=0.05)
    np.testing.assert_array_equal(off.joint_damping, np.zeros((7, 7)))
    undamped = TransposeLaw(robot, **GAINS, eL_max=0.05, joint_damping=np.zeros(7))
    np.testing.assert_array_equal(
        off.command(state, target).torque, undamped.command(state, target).torque
    )


def test_distributed_law_damps_each_robots_joints():
    """A cooperative robot's τʰ gains −D θ̇ʰ exactly, and μʰ counts D (NumPy, 1e-10 relative)."""
    system = ring_of_robots(3).system  # three planar3 arms holding a disc
    gains = dict(kL=3e4, kA=3e4, KL=[2e3, 2e3], KA=2e3)
    d = np.array([50.0, 20.0, 10.0])
    thetas = [np.array([-0.8, 1.5, 0.8]), np.array([-0.7, 1.4, 0.9]), np.array([-0.9, 1.6, 0.7])]
    rates = [np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.1, -0.2]), np.zeros(3)]
    state = system.state(gjmctl.Pose.from_rpy((0.0, 0.0, 0.2), (0.1, -0.2, 0.0)), thetas, rates)
    target = StationaryTarget(np.eye(3), np.array([0.3, 0.2, 0.0])).target(0.0)
    plain = DistributedLaw(system, 0, TransposeLaw(system.robots[0], **gains), 0.33)
    damped = DistributedLaw(
        system, 0, TransposeLaw(system.robots[0], **gains, joint_damping=d), 0.33
    )
    measurement = measure(state, 0)
    base, out = plain.command(measurement, target), damped.command(measurement, target)
    np.testing.assert_allclose(out.torque, base.torque - d * rates[0], rtol=1e-12, atol=1e-9)
    law = damped.law
    expected = numpy_margin(
        out.reduced_inertia, out.gjm.gjm, law.task_gains(law.gains).damping, np.diag(d), 0.01
    )
    assert damped.damping_margin(measurement, 0.01) == pytest.approx(expected, rel=1e-10)


def test_zero_joint_damping_leaves_a_run_unchanged():
    """``joint_damping = 0`` gives the record of no key, bit for bit (0.5 s of sixdof_basic)."""
    plain = run_scenario("sixdof_basic", simulation__duration=0.5)
    zero = run_scenario("sixdof_basic", simulation__duration=0.5, controller__joint_damping=0.0)
    for channel in ("theta_dot", "torque_command", "damping_margin", "lyapunov"):
        np.testing.assert_array_equal(plain[channel], zero[channel])


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("-1.0", "≥ 0"),
        ("[1.0, -0.5, 0, 0, 0, 0]", "≥ 0"),
        ('"lots"', "wrong type"),
        ("true", "wrong type"),
        ("[[1.0, 0], [0, 1.0]]", "numbers"),
        ("[1.0, 2.0]", "list of 6 numbers"),
        ("nan", "finite"),
    ],
)
def test_bad_joint_damping_is_a_scenario_error(value: str, message: str):
    """Each bad value is refused once, naming the scenario and the key."""
    text = SIXDOF_SCENARIO.replace("kA = 150.0", f"kA = 150.0\njoint_damping = {value}")
    with pytest.raises(ScenarioError, match="joint_damping") as caught:
        run_scenario(parse_scenario(text), simulation__duration=0.01)
    assert message in str(caught.value)


def test_the_inverse_law_refuses_joint_damping():
    text = SIXDOF_SCENARIO.replace('law = "transpose"', 'law = "inverse"').replace(
        "kA = 150.0", "kA = 150.0\njoint_damping = 1.0"
    )
    with pytest.raises(ScenarioError, match=r"\['joint_damping'\] do not apply to law = 'inverse'"):
        parse_scenario(text)


def test_joint_damping_matrix_refuses_a_matrix_in_python():
    with pytest.raises(GainError, match="joint_damping must be a number >= 0 or a list of 7"):
        TransposeLaw(panda(), **GAINS, joint_damping=np.eye(7))


def test_a_cooperative_scenario_takes_joint_damping():
    """The key reaches every robot of a [coop] run: μʰ rises and the torques change.

    Measured over 5 periods of coop_basic with d = (100, 50, 20) N·m·s/rad: μ 0.3797 → 0.3800,
    torques by up to 2.5e-4 N·m (the joints start at rest, so D θ̇ʰ is small at first).
    """
    plain = run_scenario("coop_basic", simulation__duration=0.05)
    damped = run_scenario(
        "coop_basic", simulation__duration=0.05, controller__joint_damping=[100.0, 50.0, 20.0]
    )
    assert (damped["damping_margin"] > plain["damping_margin"]).all()
    assert not np.array_equal(damped["torque_command"], plain["torque_command"])
