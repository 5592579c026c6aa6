"""The design of T and the gains (§design) and the sampled linearization (§sampled-linearization).

The linearization is checked against closed forms (one joint: the characteristic
polynomials of the held-torque loop with and without delay), against a
time-domain simulation of the same linear system, and against the task-space
form of the same loop. The design's boundaries are checked against the true
boundaries found by bisecting T (or the gain scale s) in full simulations.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import relative_error, robot_named

import gjmctl
from gjmctl.cli import main
from gjmctl.design import (
    JointGains,
    design_scenario,
    joint_gains,
    sampled_loop,
    sampled_spectral_radius,
    scaled_gains,
    suggested_scenario,
)
from gjmctl.exceptions import DivergenceError
from gjmctl.sim.limits import JointLimitWarning
from gjmctl.sim.spec import Scenario, parse_scenario

#: A 7-DOF Panda on robot A's satellite body with the paper's gains (those of sixdof_basic):
#: μ is about 75 at its start pose at T = 0.01 s, so the run diverges at once.
PANDA_PAPER_GAINS = """
name = "panda_paper_gains"
[robot]
arm = "panda"
[initial]
theta = [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]
[target]
theta = [0.4, -0.3, 0.2, -1.8, 0.1, 1.6, 0.6]
[controller]
law = "transpose"
kL = 150.0
kA = 150.0
KL = [300.0, 150.0, 600.0]
KA = [10.0, 10.0, 50.0]
eL_max = 0.2
eA_max = 0.2
[simulation]
period = 0.01
duration = 2.0
plant = "torque"
max_step = 0.0025
"""
#: Control periods of each bisection run (1.4 s for robot A near its boundary, 10 s at planar3's
#: 0.05 s: the cost is per step) and bisection steps: 7 halvings of a ±30 % bracket leave it 0.5 %
#: wide, well inside the 10 % the design must meet.
BISECTION_PERIODS, BISECTION_STEPS, BRACKET = 200, 7, 0.3
#: Periods per window of the joint-rate envelope in :func:`diverges`, and the windows that hold
#: the start transient (with a delay, the response to the start peaks a period or more late).
WINDOW, START_WINDOWS = 8, 2
#: Length of the run the design reads in these tests [s].
DESIGN_RUN = 1.5


def same_roots(matrix: np.ndarray, roots: np.ndarray, tolerance: float) -> bool:
    """Whether ``matrix`` has the eigenvalues ``roots`` (with multiplicity), to ``tolerance``."""
    left = list(np.linalg.eigvals(matrix))
    if len(left) != len(roots):
        return False
    for root in roots:
        nearest = int(np.argmin([abs(value - root) for value in left]))
        if abs(left.pop(nearest) - root) > tolerance:
            return False
    return True


def _scalar(stiffness: float, damping: float) -> JointGains:
    return JointGains(np.array([[stiffness]]), np.array([[damping]]))


@pytest.mark.parametrize(("damping", "stiffness"), [(300.0, 0.0), (300.0, 150.0), (100.0, 5e4)])
def test_one_joint_without_delay_has_the_held_torque_polynomial(damping, stiffness):
    # H θ̈ = −k θ − K θ̇ held over T, a = TK/H, b = T²k/H: z² − (2 − a − b/2) z + (1 − a + b/2)
    # (z − (1 − a) without stiffness), worked by hand in §sampled-linearization. Rounding: 1e-12.
    inertia, period = 2.0, 0.01
    a, b = period * damping / inertia, period**2 * stiffness / inertia
    loop = sampled_loop(np.array([[inertia]]), _scalar(stiffness, damping), period)
    expected = [1.0, -(2 - a - b / 2), 1 - a + b / 2] if stiffness else [1.0, -(1 - a)]
    assert same_roots(loop.matrix, np.roots(expected), 1e-12)
    assert loop.neutral_modes == (0 if stiffness else 1)  # no stiffness: the offset is neutral


def test_one_period_delay_on_the_damping_loop_gives_z2_minus_z_plus_mu():
    # Robot A's damping loop alone (no stiffness) with a one-period delay: every eigenvalue μ_i
    # of T H*⁻¹ J*ᵀ K_d J* gives z² − z + μ_i = 0, stable only for μ < 1 (§sampled-linearization).
    robot = robot_named("sixdof")
    law = gjmctl.build(gjmctl.load_scenario("sixdof_basic")).controller
    state = robot.state([-0.5, -1.0, 2.0, 0.0, 0.5236, 1.5708])
    period = 0.01
    damping = joint_gains(state, law).damping
    gains = JointGains(np.zeros_like(damping), damping)
    inertia = state.reduced_inertia
    mus = period * np.linalg.eigvals(np.linalg.solve(inertia, damping)).real
    roots = np.concatenate([np.roots([1.0, -1.0, mu]) for mu in mus])
    loop = sampled_loop(inertia, gains, period, delay=1.0)
    assert same_roots(loop.matrix, roots, 1e-10)
    # The boundary is μ_max = 1: radius 1 there (|z|² = μ for the complex pair), to rounding.
    boundary = period / mus.max()
    assert sampled_loop(inertia, gains, 0.999 * boundary, 1.0).radius < 1.0
    assert sampled_loop(inertia, gains, 1.001 * boundary, 1.0).radius > 1.0
    # A half-period delay: z² − (1 − μ/2) z + μ/2, whose complex pair reaches |z| = 1 at μ = 2.
    half = np.concatenate([np.roots([1.0, -(1 - mu / 2), mu / 2]) for mu in mus])
    loop = sampled_loop(inertia, gains, period, delay=0.5)
    assert same_roots(loop.matrix, half, 1e-10)


@pytest.mark.parametrize("delay", [0.0, 0.25, 1.0, 1.75])  # fractions exact in binary
def test_the_delayed_loop_matrix_matches_a_time_domain_simulation(delay):
    # One joint with stiffness, delay d: the held command schedule simulated in time (fine steps,
    # u(k − m − 1) until kT + fT, then u(k − m)) against powers of the loop matrix, built
    # independently of it; each fine step is exact for its constant torque: only rounding is left.
    inertia, stiffness, damping, period = 2.0, 400.0, 150.0, 0.01
    loop = sampled_loop(np.array([[inertia]]), _scalar(stiffness, damping), period, delay)
    whole, fraction = int(np.floor(delay)), delay - np.floor(delay)
    held = whole + 1 if fraction > 0 else whole
    offset, rate = 0.1, 0.0
    commands = [0.0] * (held + 1)  # commands[j] = u(k − j); the past ones are 0 (at rest)
    state = np.array([offset, rate, *commands[1 : held + 1]])
    expected = [state]
    fine = 400
    for _ in range(30):
        commands = [-stiffness * offset - damping * rate, *commands[:-1]]
        for step in range(fine):
            t = step / fine
            u = commands[whole + 1] if t < fraction else commands[whole]
            h = period / fine
            offset += rate * h + 0.5 * u / inertia * h * h
            rate += u / inertia * h
        expected.append(np.array([offset, rate, *commands[:held]]))
    z = expected[0]
    for k in range(1, len(expected)):
        z = loop.matrix @ z
        assert relative_error(z, expected[k]) < 1e-9  # rounding over 400 fine steps a period


def test_the_controlled_modes_of_a_redundant_arm_are_those_of_the_task_space_loop():
    # A 7-DOF Panda: without joint damping one offset and one self-motion rate are neutral and left
    # out; the rest is the task-space loop ÿ = −Λ⁻¹(K_e y + K_d ẏ), Λ⁻¹ = J* H*⁻¹ J*ᵀ (same
    # radius to rounding, 1e-9). With joint damping only the offset is neutral.
    robot = robot_named("panda")
    state = robot.state([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8])
    law = gjmctl.control.TransposeLaw(robot, 150.0, 150.0, [30.0, 15.0, 60.0], [1.0, 1.0, 5.0])
    period = 0.01
    gains = joint_gains(state, law)
    if getattr(law, "joint_damping", None) is not None:  # a law with D = 0 adds nothing
        assert not np.any(law.joint_damping)
    loop = sampled_loop(state.reduced_inertia, gains, period)
    assert loop.neutral_modes == 2
    assert loop.matrix.shape == (12, 12)
    task = law.task_gains(law.gains)
    gjm = state.gjm
    mobility = gjm @ np.linalg.solve(state.reduced_inertia, gjm.T)  # Λ⁻¹
    task_loop = sampled_loop(
        np.linalg.inv(mobility), JointGains(task.stiffness, task.damping), period
    )
    assert abs(loop.radius - task_loop.radius) < 1e-9
    damped = JointGains(gains.stiffness, gains.damping + 0.5 * np.eye(robot.n))
    assert sampled_loop(state.reduced_inertia, damped, period).neutral_modes == 1


def test_gains_scaled_by_s_at_t_run_as_the_gains_at_s_t():
    # Zero momentum, no gravity: θ(t) ↦ θ(st) maps the run at (T, s) onto the run at (sT, 1), so
    # the largest scale is T_max / T (gjmctl.design.scaling). One RK4 step a period in both runs,
    # so even the integrator maps exactly: the same q at step k and the same μ, to rounding.
    scenario = gjmctl.load_scenario("sixdof_basic").with_overrides({"simulation.duration": 0.5})
    scale = 0.6
    slow = gjmctl.run_scenario(
        scenario.with_overrides(
            {**scaled_gains(scenario.controller, scale), "simulation.max_step": 0.01}
        )
    )
    fast = gjmctl.run_scenario(
        scenario.with_overrides(
            {"simulation.period": 0.006, "simulation.duration": 0.3, "simulation.max_step": 0.006}
        )
    )
    assert slow.steps == fast.steps
    assert relative_error(slow["q"], fast["q"]) < 1e-9
    assert relative_error(slow["damping_margin"], fast["damping_margin"]) < 1e-12


def _record(scenario: Scenario) -> gjmctl.RunRecord:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", JointLimitWarning)  # a diverging arm spins its joints
        try:
            return gjmctl.run(gjmctl.build(scenario))
        except DivergenceError as error:
            return error.record


def diverges(record: gjmctl.RunRecord) -> bool:
    """Whether the joint rates carry a growing oscillation (not a fixed threshold).

    The second difference θ̇(k+1) − 2θ̇(k) + θ̇(k−1) removes the smooth motion and keeps the
    sampled loop's oscillation; its envelope is taken over windows of :data:`WINDOW` periods.
    Each run starts with a jump (a step target), so the first :data:`START_WINDOWS` windows hold
    the start transient: the oscillation grew if a later window's envelope exceeds theirs (a run
    stopped by the loop's divergence check grew too).
    """
    if not record.complete:
        return True
    wiggle = np.abs(np.diff(record["v"][:, 6:], 2, axis=0)).max(axis=1)
    windows = np.array_split(wiggle, max(START_WINDOWS + 1, len(wiggle) // WINDOW))
    envelope = np.array([window.max() for window in windows])
    return bool(envelope[START_WINDOWS:].max() > envelope[:START_WINDOWS].max())


def bisected(scenario: Scenario, predicted: float, field: str) -> float:
    """The boundary in T (``field = "period"``) or in s (``"scale"``) found in simulation."""

    def trial(value: float) -> Scenario:
        period = value if field == "period" else scenario.simulation.period
        change = (
            {"simulation.period": value}
            if field == "period"
            else scaled_gains(scenario.controller, value)
        )
        return scenario.with_overrides(
            {**change, "simulation.duration": BISECTION_PERIODS * period}
        )

    low, high = (1.0 - BRACKET) * predicted, (1.0 + BRACKET) * predicted
    assert not diverges(_record(trial(low))) and diverges(_record(trial(high)))
    for _ in range(BISECTION_STEPS):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if diverges(_record(trial(middle))) else (middle, high)
    return 0.5 * (low + high)


def _planar_near(stiffness: float = 5e4, delay: float = 0.0) -> Scenario:
    """Robot B with a stationary target near its start (a 0.01 rad step of two joints)."""
    text = gjmctl.load_scenario("planar_case1").text
    text = text.replace("position = [4.831, 3.561, 0.0]", "theta = [-0.79, 1.51, 0.8]")
    text = text.replace('motion = "straight_line"', 'motion = "stationary"')
    text = text.replace("kL = 5e4", f"kL = {stiffness}").replace("kA = 5e4", f"kA = {stiffness}")
    return parse_scenario(text).with_overrides({"digital.delay": delay})


def _panda_moderate() -> Scenario:
    gains = {
        "controller.kL": 200.0,
        "controller.kA": 20.0,
        "controller.KL": 100.0,
        "controller.KA": 2.0,
    }
    return parse_scenario(PANDA_PAPER_GAINS).with_overrides(gains)


@pytest.mark.parametrize(
    ("scenario", "field", "bound"),
    [
        pytest.param(
            lambda: gjmctl.load_scenario("sixdof_fast_wrist"),
            "period",
            "damping margin",
            id="sixdof",
        ),
        # the three longest cases (12, 7 and 6 s) run with the slow tests, which CI runs too
        pytest.param(
            _planar_near, "period", "damping margin", id="planar3", marks=pytest.mark.slow
        ),
        # k = 1e6 against K = 5e3: the stiffness bound T < 2K/k (0.01 s) comes long before
        # μ = 2 (0.049 s), and only the radius sees it.
        pytest.param(lambda: _planar_near(1e6), "period", "spectral radius", id="planar3-stiff"),
        pytest.param(_panda_moderate, "scale", "damping margin", id="panda"),
        # A one-period delay: about μ < 1, half the period of μ < 2.
        pytest.param(
            lambda: gjmctl.load_scenario("sixdof_fast_wrist").with_overrides(
                {"digital.delay": 1.0}
            ),
            "period",
            "spectral radius",
            id="sixdof-delay1",
            marks=pytest.mark.slow,
        ),
        pytest.param(
            lambda: _planar_near(delay=0.5),
            "period",
            "spectral radius",
            id="planar3-delay0.5",
            marks=pytest.mark.slow,
        ),
    ],
)
def test_the_predicted_boundary_is_within_10_percent_of_the_simulated_one(scenario, field, bound):
    # The tolerance: 10 %. Measured (docs/experiments.md#design): 0.2–1.2 %.
    scenario = scenario()
    design = design_scenario(scenario, duration=DESIGN_RUN).design
    assert design.bound == bound
    predicted = getattr(design.largest, field)
    true = bisected(scenario, predicted, field)
    assert abs(true / predicted - 1.0) < 0.1
    if bound == "spectral radius":  # μ < 2 alone would be far off here
        assert abs(true / getattr(design.by_damping_margin, field) - 1.0) > 0.25


def test_a_mounted_arm_with_the_papers_gains_gets_settings_that_converge():
    # The Panda with robot A's gains diverges at once (μ ≈ 75); the suggested gains run through
    # with μ at most the design's 2m = 1.6 and W(k) of eq. (22) falling at every step (to
    # rounding, 1e-12 of W(0)), the pose errors with it.
    scenario = parse_scenario(PANDA_PAPER_GAINS)
    with pytest.raises(DivergenceError):
        gjmctl.run(gjmctl.build(scenario))
    result = design_scenario(scenario, duration=3.0)  # the motion of the run checked below
    assert result.motion.diverged and result.motion.scale < 0.05
    suggestion = suggested_scenario(result)
    assert suggestion.simulation.period == scenario.simulation.period
    record = gjmctl.run(gjmctl.build(suggestion.with_overrides({"simulation.duration": 3.0})))
    assert record.complete
    assert np.nanmax(record["damping_margin"]) <= 1.6 * (1 + 1e-6)
    lyapunov = record["lyapunov"]
    assert np.all(np.diff(lyapunov) <= 1e-12 * lyapunov[0])
    for channel in ("position_error", "orientation_error"):
        error = np.linalg.norm(record[channel], axis=1)
        assert error[-1] < 0.98 * error[0]


def test_the_radius_of_a_state_is_the_loops():
    # sampled_spectral_radius is sampled_loop on the state's H* and the law's joint gains.
    setup = gjmctl.build(gjmctl.load_scenario("sixdof_fast_wrist"))
    state = setup.robot.state_at(setup.initial.q)
    law = setup.controller
    loop = sampled_loop(state.reduced_inertia, joint_gains(state, law, 0.7), 0.01, 0.5)
    assert sampled_spectral_radius(state, law, 0.01, 0.5, 0.7) == loop.radius
    assert law.damping_margin(state, 0.01) == pytest.approx(2.779, abs=1e-3)


def test_design_command_writes_a_scenario_that_runs_and_a_figure(tmp_path, capsys):
    output, figure = tmp_path / "designed.toml", tmp_path / "design.png"
    arguments = ["design", "sixdof_fast_wrist", "-o", str(output), "--figure", str(figure)]
    assert main([*arguments, "--duration", "1.0", "--change", "period"]) == 0
    printed = capsys.readouterr().out
    assert "used: damping margin" in printed and str(output) in printed
    assert figure.stat().st_size > 10_000
    designed = gjmctl.load_scenario(output)
    assert designed.controller == gjmctl.load_scenario("sixdof_fast_wrist").controller
    assert 0.005 < designed.simulation.period < 0.006  # 0.8 × 0.0072 s
    record = gjmctl.run_scenario(designed, simulation__duration=1.0)
    assert record.complete and not diverges(record)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["coop_basic"], "single-robot scenarios only"),
        (["planar_tracking_velocity"], "valid: 'torque'"),
        (["sixdof_basic", "--margin", "1.5"], "valid: numbers in (0, 1]"),
        (["sixdof_basic", "--delay", "-1"], "valid: numbers from 0 to 100"),
    ],
)
def test_design_refuses_what_it_does_not_cover_in_one_line(arguments, message, tmp_path, capsys):
    assert main(["design", *arguments, "-o", str(tmp_path / "x.toml")]) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert not (tmp_path / "x.toml").exists()


@pytest.mark.parametrize(
    ("option", "example"), [("-o", "designed.toml"), ("--figure", "figure.png")]
)
def test_a_folder_given_for_an_output_is_refused_with_a_fitting_file_name(
    option, example, tmp_path, capsys
):
    """Before any run: the message suggests a file of the right kind inside the folder."""
    arguments = ["design", "sixdof_basic", "-o", str(tmp_path / "x.toml"), option, str(tmp_path)]
    assert main(arguments) == 2
    error = capsys.readouterr().err
    assert f"is a folder; give a file name, e.g. {tmp_path / example}" in error
