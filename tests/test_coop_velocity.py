"""Cooperative velocity servos (eqs. (47)–(50), experiment 5.3.3).

Measured values (T = 0.01 s, T1 = 0.001 s, ideal servos, RK4 at T1) are
stated next to each tolerance.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from benchmarks.ring import ring_of_robots
from gjmctl.control import TransposeLaw
from gjmctl.coop import OBJECT_532
from gjmctl.coop.control import DistributedLaw, measure
from gjmctl.coop.two_rate import share_model
from gjmctl.exceptions import GjmctlError
from gjmctl.pose import Pose
from gjmctl.sim import build, run_scenario
from gjmctl.sim.spec import load_scenario, parse_scenario

WRENCH = np.array([30.0, -20.0, 0.0, 0.0, 0.0, 15.0])  # [F; τ] on the object [N, N·m]
PLANAR = [0, 1, 5]


@functools.cache
def run(name: str) -> gjmctl.RunRecord:
    return run_scenario(name)


def variant_text(name: str, *replacements: tuple[str, str]) -> gjmctl.Scenario:
    """Bundled scenario ``name`` with lines of its TOML replaced (``(old, new)`` pairs)."""
    scenario = load_scenario(name)
    text = scenario.text
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    return parse_scenario(text, scenario.path)


def with_wrench(duration: float) -> gjmctl.RunRecord:
    wrench = ", ".join(f"{value:.1f}" for value in WRENCH)
    scenario = variant_text(
        "coop_velocity",
        (
            "observer_time_constant = 1.0",
            f"observer_time_constant = 1.0\nobject_wrench = [{wrench}]",
        ),
        ("duration = 15.0", f"duration = {duration}"),
    )
    return run_scenario(scenario)


def test_share_models_add_up_to_the_tree():
    """Σ_h of robot h's model (47) is the whole tree's dynamics in ζ coordinates.

    Object rows of Hʰ and cʰ summed over h (Σ A_h = E) equal the tree's; each
    robot's joint rows are the tree's rows of its joints. This is why the sum of
    the observers' estimates is the external wrench on the object.
    """
    ring = ring_of_robots(3, obj=OBJECT_532, theta=(-1.0, 2.0, 0.6))
    system = ring.system
    rng = np.random.default_rng(0)
    pose = Pose.from_rpy((0.0, 0.0, 0.3), (0.2, 0.1, 0.0))
    state = system.state(pose, ring.thetas, [rng.normal(size=3) for _ in range(3)])
    law = TransposeLaw(system.robots[0], kL=1.0, kA=1.0, KL=[1.0, 1.0], KA=1.0)
    laws = [DistributedLaw(system, h, law, share) for h, share in enumerate((0.33, 0.33, 0.34))]
    models = [share_model(law, measure(state, h)) for h, law in enumerate(laws)]
    mass = pin.crba(system.model, system.data, state.q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    rotation = state.object_pose.rotation
    s = np.zeros((system.model.nv, system.model.nv))  # ν = S ζ_c
    s[:3, :3] = s[3:6, 3:6] = rotation.T
    for h, branch in enumerate(system.branches):
        for i, index in enumerate(branch.v_indices):
            s[index, 6 + 3 * h + i] = 1.0
    acceleration = np.zeros(system.model.nv)
    acceleration[:3] = -np.cross(state.v[3:6], state.v[:3])
    tree_inertia = s.T @ mass @ s
    tree_bias = s.T @ pin.rnea(system.model, system.data, state.q, state.v, acceleration)
    summed = np.zeros_like(tree_inertia)
    for h, model in enumerate(models):
        rows = [*range(6), *range(6 + 3 * h, 9 + 3 * h)]
        summed[np.ix_(rows, rows)] += model.inertia
        assert model.bias[6:] == pytest.approx(tree_bias[rows[6:]], abs=1e-9)
        assert model.velocity[:6] == pytest.approx(state.object_twist, abs=1e-12)
    # Measured: 6e-11 on entries up to 1.8e5.
    assert np.abs(summed - tree_inertia).max() < 1e-8
    assert sum(m.bias[:6] for m in models) == pytest.approx(tree_bias[:6], abs=1e-9)


def test_observers_estimate_a_constant_object_wrench_with_a_first_order_lag():
    """Σ_h f̂ʰ follows a step of the external wrench as 1 − e^{−t/Tf}.

    The sum over robots is tested, not each robot against A_h times the
    wrench: each fʰ also holds the interaction wrenches the robots exert on
    one another through the object (up to ~30 N·m here, driven by the
    controllers), and these cancel exactly in the sum (Newton's third law;
    Σ A_h = E), which leaves the external wrench alone.
    """
    record = with_wrench(1.5)
    time = record["time"]
    estimates = record["estimated_wrench"]
    assert estimates.shape == (time.size, 3, 6)
    total = estimates.sum(axis=1)
    at_tf = int(np.argmin(np.abs(time - 1.0)))
    ratio = total[at_tf, PLANAR] / WRENCH[PLANAR]
    # Measured 0.63212, 0.63213, 0.63195 against 1 − e^{−1} = 0.63212. The
    # discrete filter's step response is exactly 1 − a^k; what is left is the
    # O(T1) error of the backward-difference accelerations with servo rates
    # that step at each T1 (it grows with the system's speed: 0.7 % of the
    # yaw moment after 3 s). Tolerance ±0.5 percentage points.
    assert ratio == pytest.approx(np.full(3, 1.0 - np.exp(-1.0)), abs=5e-3)
    halfway = int(np.argmin(np.abs(time - 0.5)))
    assert total[halfway, PLANAR] / WRENCH[PLANAR] == pytest.approx(
        np.full(3, 1.0 - np.exp(-0.5)), abs=5e-3
    )
    progress = total[1:, 0] / WRENCH[0]
    assert np.all(np.diff(progress) > 0.0)  # a monotone first-order approach
    assert np.all(estimates[:, :, [2, 3, 4]] == 0.0)  # planar task: other rows not estimated
    # The plant's momentum balance: P(t) = F t (measured to 1e-11 kg·m/s).
    assert record["momentum_linear"][-1] == pytest.approx(WRENCH[:3] * time[-1], abs=1e-6)


def test_coop_velocity_tracks_like_the_torque_input_case():
    velocity, torque = run("coop_velocity"), run("coop_tracking")
    assert velocity.meta["plant"] == "velocity_servo" and torque.meta["plant"] == "torque"
    moving = velocity["time"] <= 10.0 + 1e-9
    peak_velocity = np.linalg.norm(velocity["position_error"][moving], axis=1).max()
    peak_torque = np.linalg.norm(torque["position_error"][moving], axis=1).max()
    # Measured peak |e_L| during the motion: 7.06e-3 m (velocity servos) vs
    # 7.05e-3 m (torque input), ratio 1.002.
    assert peak_velocity < 1.5 * peak_torque
    # Measured final |e_L| at 15 s: 1.6e-5 m (velocity) vs 8.1e-6 m (torque).
    assert np.linalg.norm(velocity["position_error"][-1]) < 1e-4
    rates = velocity["rate_command"]
    assert np.all(np.isfinite(rates[:-1])) and np.all(np.isnan(rates[-1]))
    assert np.all(np.isnan(velocity["torque_applied"]))
    # Joint rates follow the commands (ideal servos): the rates at (k+1)T are the
    # last T1 command of period k, measured within 2.1e-3 rad/s of its first.
    assert np.abs(velocity["theta_dot"][1:] - rates[:-1]).max() < 1e-2


def test_momentum_stays_zero_without_external_wrench():
    record = run("coop_velocity")
    # Measured: |P| ≤ 2.3e-11 kg·m/s, |L| ≤ 1.1e-10 kg·m²/s over 15 s (the
    # plant solves the root twist from the momentum at every RK4 stage).
    assert np.abs(record["momentum_linear"]).max() < 1e-8
    assert np.abs(record["momentum_angular"]).max() < 1e-8
    # Without an external wrench the interaction wrenches sum to zero: measured
    # |Σ_h f̂ʰ| ≤ 0.18 while the single estimates reach 63 (N, N·m).
    assert np.abs(record["estimated_wrench"].sum(axis=1)).max() < 1.0


@pytest.mark.parametrize(
    ("replacement", "message"),
    [
        (("rate_period = 0.001", "rate_period = 0.003"), "must divide period T"),
        (("rate_period = 0.001", "rate_period = 0.0"), r"rate_period = 0\.0; expected the servo"),
        (("rate_period = 0.001\n", ""), "needs rate_period"),
        (
            ("observer_time_constant = 1.0", "observer_time_constant = 0.0"),
            r"observer time constant Tf in s \(positive and finite\)",
        ),
        (
            ("observer_time_constant = 1.0", "object_wrench = [1.0, 2.0]"),
            r"object_wrench = \[1\.0, 2\.0\]; .*\(6 numbers, got 2\)",
        ),
        (
            ("observer_time_constant = 1.0", 'faults = [{ robot = 2, time = 2.5, mode = "limp" }]'),
            "faults with plant = .velocity_servo. need servo = .torque.",
        ),
        (
            ('plant = "velocity_servo"', 'plant = "velocity_servo"\nservo_time_constant = 0.01'),
            "ideal servos only",
        ),
        (
            ('plant = "velocity_servo"', 'plant = "torque"'),
            "observer_time_constant needs",
        ),
    ],
)
def test_bad_velocity_servo_settings(replacement, message):
    with pytest.raises(GjmctlError, match=message):  # when read, or else when built
        build(variant_text("coop_velocity", replacement))


def test_each_observer_estimates_its_true_wrench():
    """Fig. 16 per robot: f̂ʰ against the fʰ it estimates (docs/theory.md#observed-wrench).

    The record's ``share_wrench`` is fʰ = w_h + A_h (F_ext − Σ_j w_j) averaged
    over each period, from the branches' momenta (independent of the observer,
    which works from robot h's model residual); passed through the observer's own
    filter (T_f = 1 s), it must match each estimate after 3 T_f to 2 % of each
    task row's peak. Measured: at most 1.03 % (robot 2's y force), most rows 0.03-0.6 %.
    """
    from gjmctl.coop.observer import first_order_filter

    record = run("coop_velocity")
    truth = first_order_filter(
        record["share_wrench"], record.meta["period"], record.meta["observer_time_constant"]
    )
    late = record["time"] > 3.0
    estimates = record["estimated_wrench"][late][:, :, PLANAR]
    expected = truth[late][:, :, PLANAR]
    peak = np.abs(expected).max(axis=0)  # per robot and task row
    assert (peak > 1.0).all(), peak  # every robot carries a real load [N, N·m]
    error = np.abs(estimates - expected).max(axis=0)
    assert (error <= 0.02 * peak).all(), error / peak
