"""The tuned design's parts (§tuned-design): frozen loops of many configurations at once, the
gain blocks, the limits every choice is brought inside, the predicted and the measured
settling time, and the command's refusals.

The batched loops are checked against the one-configuration loop of
:func:`gjmctl.design.sampled_loop` (itself checked against closed forms and a time-domain
simulation in tests/test_design.py); the gain blocks against the law the written scenario
builds; the limits on generated gains (hypothesis). The runs of whole designs — the arms,
the constraints, the figure — are tests/test_tuned_design_runs.py's.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import robot_named
from hypothesis import given, settings
from hypothesis import strategies as st

import gjmctl
from gjmctl.cli import main
from gjmctl.design import JointGains, sampled_loop
from gjmctl.design.approach import Approach, predicted_settling
from gjmctl.design.frozen import damping_ratios, decay_rates, frozen_loops
from gjmctl.design.gain_blocks import BLOCKS, check_keep, gain_blocks
from gjmctl.design.inside import Limits, damping_margin, inside, stable_with_margin, torque_ratio
from gjmctl.design.trials import settling_time
from gjmctl.design.tuned import start_torque
from gjmctl.exceptions import GainError, UnknownNameError
from gjmctl.sim.spec import parse_scenario

#: The Panda of tests/test_design.py on robot A's base, and a pose inside its limits.
PANDA = "panda"
PANDA_THETA = [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]
#: A scenario on robot A with the paper's gains (its gains are the blocks' starting values).
SIXDOF = """
name = "blocks"
[robot]
model = "sixdof"
[initial]
theta = [-0.5, -1.0, 2.0, 0.0, 0.5236, 1.5708]
[target]
theta = [0.5, -0.6, 1.6, 0.0, 0.5707963267948966, 0.0]
[controller]
law = "transpose"
kL = 150.0
kA = 150.0
KL = [300.0, 150.0, 600.0]
KA = [[10.0, 1.0, 0.0], [1.0, 10.0, 0.0], [0.0, 0.0, 50.0]]
eL_max = 0.2
eA_max = 0.2
[simulation]
period = 0.01
duration = 1.0
"""
#: Factors a property test draws: e^-6 to e^6 on each parameter.
FACTORS = st.floats(-6.0, 6.0, allow_nan=False).map(math.exp)


def _configurations(robot: gjmctl.Robot, theta: list[float], count: int = 6) -> np.ndarray:
    """Configurations of ``robot`` near ``theta`` (joint offsets of ±0.3 rad, base at rest)."""
    rng = np.random.default_rng(3)
    return np.array([robot.configuration(np.asarray(theta) + rng.uniform(-0.3, 0.3, robot.n))
                     for _ in range(count)])  # fmt: skip


def _setup(text: str = SIXDOF):
    setup = gjmctl.build(parse_scenario(text))
    start = setup.robot.state_from_qv(setup.initial.q, setup.initial.v)
    return setup, start


@pytest.mark.parametrize(("name", "delay", "joint"), [
    ("sixdof", 0.0, 0.0), ("sixdof", 0.5, 0.0), ("sixdof", 1.0, 0.0),
    (PANDA, 0.0, 0.0), (PANDA, 0.0, 0.8), (PANDA, 0.25, 0.8),
])  # fmt: skip
def test_the_frozen_loops_have_the_one_configuration_loops_radius(name, delay, joint):
    # Every offset kept and the neutral modes (eigenvalue 1) left out by count, against
    # sampled_loop's quotient (a Panda has one neutral offset, and without joint damping a
    # neutral self-motion rate too): the same radius to rounding (1e-9; the self-motion's
    # double eigenvalue 1 is found to about 1e-8 and left out, not compared).
    robot = robot_named(name)
    theta = PANDA_THETA if name == PANDA else [-0.5, -1.0, 2.0, 0.0, 0.5236, 1.5708]
    loops = frozen_loops(robot, _configurations(robot, theta))
    rows = len(robot.rows)
    stiffness = np.diag(np.r_[np.full(3, 40.0), np.full(rows - 3, 4.0)])
    damping = np.diag([30.0, 20.0, 25.0, 0.8, 1.2, 0.5][:rows])
    dampings = np.eye(robot.n) * joint if joint else None
    gains = loops.joint_gains(stiffness, damping, dampings)
    values = loops.eigenvalues(gains, 0.01, delay, damped=bool(joint))
    radii = np.nanmax(np.abs(values), axis=1)
    for k in range(loops.count):
        one = sampled_loop(loops.inertia[k], JointGains(gains.stiffness[k], gains.damping[k]), 0.01,
                           delay)  # fmt: skip
        assert abs(radii[k] - one.radius) < 1e-9
        assert np.isnan(values[k]).sum() == one.neutral_modes
    mus = loops.damping_margins(gains.damping, 0.01)
    explicit = [0.01 * np.linalg.eigvals(np.linalg.solve(h, v)).real.max()
                for h, v in zip(loops.inertia, gains.damping, strict=True)]  # fmt: skip
    assert np.allclose(mus, explicit, rtol=1e-9)


def test_decay_rates_and_damping_ratios_of_known_eigenvalues():
    # σ = −ln ρ / T; ζ = −Re s / |s| with s T = ln z: 1 for a real z in (0, 1) and for z = 0 (a
    # mode gone in a period), −ln 0.6 / √(ln² 0.6 + π²) for z = −0.6, and for a complex pair
    # the angle of ln z (worked here, not by the code under test). NaN marks a neutral mode.
    z = 0.3 + 0.4j
    values = np.array([[0.0, 0.5, np.nan], [-0.6, z, np.conj(z)]])
    rates = decay_rates(values, 0.01)
    assert rates[0] == pytest.approx(-math.log(0.5) / 0.01, rel=1e-12)
    assert rates[1] == pytest.approx(-math.log(0.6) / 0.01, rel=1e-12)
    ratios = damping_ratios(values)
    assert ratios[0] == 1.0
    flip = -math.log(0.6) / math.hypot(math.log(0.6), math.pi)
    pair = -math.log(abs(z)) / math.hypot(math.log(abs(z)), math.atan2(z.imag, z.real))
    assert ratios[1] == pytest.approx(min(flip, pair), rel=1e-12)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(st.lists(FACTORS, min_size=8, max_size=8))
def test_the_written_gains_are_the_gains_the_factors_choose(factors):
    # The overrides of any factors build a law whose task gains are the blocks' matrices (to
    # the 6 digits written), a full K_A staying symmetric positive definite (S K S).
    setup, start = _setup()
    spec = parse_scenario(SIXDOF).controller
    blocks = gain_blocks(setup.controller, spec, start.reduced_inertia, 0.01)
    factors = np.asarray(factors)
    law = gjmctl.build(parse_scenario(SIXDOF).with_overrides(blocks.overrides(factors))).controller
    expected = blocks.matrices(factors)
    written = law.task_gains(law.gains)
    assert np.allclose(written.stiffness, expected.stiffness, rtol=1e-5, atol=0.0)
    assert np.allclose(written.damping, expected.damping, rtol=1e-5, atol=1e-300)
    assert blocks.joint_damping is None  # six joints: no joint damping to choose
    # A common scale κ: stiffnesses κ², dampings κ, so the ratio K/√k of each block stays.
    scaled = blocks.matrices(blocks.scaled(factors, 0.3))
    assert np.allclose(scaled.stiffness, 0.09 * expected.stiffness, rtol=1e-12)
    assert np.allclose(scaled.damping, 0.3 * expected.damping, rtol=1e-12)


def test_kept_blocks_stay_and_a_redundant_arm_gets_a_joint_damping_to_choose():
    text = SIXDOF.replace('model = "sixdof"', 'arm = "panda"').replace(
        "theta = [-0.5, -1.0, 2.0, 0.0, 0.5236, 1.5708]", f"theta = {PANDA_THETA}"
    ).replace("theta = [0.5, -0.6, 1.6, 0.0, 0.5707963267948966, 0.0]",
              "theta = [0.4, -0.3, 0.2, -1.8, 0.1, 1.6, 0.6]")  # fmt: skip
    setup, start = _setup(text)
    spec = parse_scenario(text).controller
    blocks = gain_blocks(setup.controller, spec, start.reduced_inertia, 0.01, ("KL", "kL"))
    assert blocks.names[-1] == "joint_damping" and blocks.joint_damping.shape == (7,)
    # Its start: each joint's share of μ, T d_i / H*_ii, is JOINT_DAMPING_START = 0.05.
    shares = 0.01 * blocks.joint_damping / np.diag(start.reduced_inertia)
    assert np.allclose(shares, 0.05)
    free = dict(zip(blocks.names, blocks.free, strict=True))
    assert not free["kL"] and not any(free[f"KL[{axis}]"] for axis in "xyz") and free["kA"]
    factors = np.full(len(blocks.names), 7.0)
    scaled = blocks.scaled(factors, 0.5)
    assert scaled[0] == 7.0 and scaled[1] == 7.0 * 0.25 and scaled[-1] == 3.5
    with pytest.raises(GainError, match="no \\[controller\\] joint_damping to keep"):
        gain_blocks(setup.controller, spec, start.reduced_inertia, 0.01, ("joint_damping",))


def test_a_block_name_that_is_not_one_is_one_line_with_the_closest():
    assert check_keep(["KL", " kA ", ""]) == ("KL", "kA")
    with pytest.raises(UnknownNameError) as raised:
        check_keep(["kl"])
    message = str(raised.value)
    assert "did you mean 'kL' or 'KL'?" in message and "\n" not in message
    assert all(block in message for block in BLOCKS)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(st.lists(FACTORS, min_size=8, max_size=8))
def test_any_gains_brought_inside_keep_the_margin_the_radius_and_the_torques(factors):
    # inside() keeps μ ≤ 2m, the start torque within 100 N·m (a limit chosen to bind) and the
    # radius's margin at T/m (less 1 %), for any factors; gains already inside stay as they are.
    setup, start = _setup()
    robot = setup.robot
    spec = parse_scenario(SIXDOF).controller
    blocks = gain_blocks(setup.controller, spec, start.reduced_inertia, 0.01)
    torques = start_torque(setup.controller, start, setup.trajectory.target(0.0))
    limits = Limits(0.01, 0.0, 0.8, np.full(robot.n, 100.0), torques, 1.0)
    loops = frozen_loops(robot, _configurations(robot, [-0.5, -1.0, 2.0, 0.0, 0.5236, 1.5708]))
    brought = inside(loops, blocks, limits, np.asarray(factors))
    assert damping_margin(loops, blocks, limits, brought) <= 1.6 * (1 + 1e-12)
    assert torque_ratio(blocks, limits, brought).max() <= 1.0 + 1e-12
    assert stable_with_margin(loops, blocks, limits, brought)
    assert np.allclose(inside(loops, blocks, limits, brought), brought, rtol=1e-9, atol=0.0)


def test_the_start_torque_is_the_laws_torque_at_rest():
    # At rest the law's torque is its stiffness part: linear in k_L and k_A, as modelled.
    setup, start = _setup()
    law = setup.controller
    parts = start_torque(law, start, setup.trajectory.target(0.0))
    command = law.command(start, setup.trajectory.target(0.0)).torque
    assert np.allclose(parts[0] + parts[1], command, rtol=1e-12, atol=1e-12)


def test_the_predicted_settling_time_is_the_approach_and_the_decay():
    # Without saturation only the decay counts: ln(100) / σ (and nothing for the zero
    # orientation error). With the position saturated, the approach at v = k e_max êᵀK⁻¹ê
    # takes (e0 − e_max) / v, then the decay from e_max to 1 % of e0; doubling k_L halves v.
    rate, damping = 2.0, np.diag([100.0, 50.0, 200.0])
    free = Approach(np.array([0.0, 0.3, 0.0]), np.zeros(3), 0.0, math.inf, math.inf)
    decay = math.log(100.0) / rate
    assert predicted_settling(free, (100.0, 10.0), damping, damping, rate) == pytest.approx(decay)
    far = free._replace(position_limit=0.1)
    speed = 100.0 * 0.1 / 50.0  # along y: 1 / K_yy
    expected = (0.3 - 0.1) / speed + math.log(0.1 / 0.003) / rate
    assert predicted_settling(far, (100.0, 10.0), damping, damping, rate) == pytest.approx(expected)
    faster = predicted_settling(far, (200.0, 10.0), damping, damping, rate)
    assert faster == pytest.approx(0.5 * (0.3 - 0.1) / speed + math.log(0.1 / 0.003) / rate)
    assert predicted_settling(far, (100.0, 10.0), damping, damping, -1.0) == math.inf
    at_the_frame = free._replace(linear=np.zeros(3))  # a moving target that starts there
    assert predicted_settling(at_the_frame, (1.0, 1.0), damping, damping, rate) == pytest.approx(
        decay
    )


def test_the_settling_time_is_when_both_errors_stay_within_one_percent_of_their_largest():
    # e_L decays as e^−t, e_A as e^−2t after rising to its largest at t = 0.1 s: the band is
    # 1 % of each largest, so e_L settles at the first step past ln(100) s and sets the time.
    time = np.arange(0.0, 8.0, 0.01)
    position = np.exp(-time)[:, None] * [1.0, 0.0, 0.0]
    angle = np.where(time < 0.1, time, 0.1 * np.exp(-2.0 * (time - 0.1)))
    record = _Record(time, position, angle[:, None] * [0.0, 0.0, 1.0])
    expected = time[np.flatnonzero(np.exp(-time) > 0.01)[-1] + 1]
    assert settling_time(record) == expected
    assert settling_time(record._replace(complete=False)) == math.inf
    short = _Record(time[:300], position[:300], record.angle[:300])
    assert settling_time(short) == math.inf  # still outside at its last step


class _Record(SimpleNamespace):
    """What settling_time reads of a record: time, the two error channels, complete, steps."""

    def __init__(self, time, position, angle, complete=True):
        super().__init__(time=time, position=position, angle=angle, complete=complete,
                         steps=len(time))  # fmt: skip

    def __getitem__(self, channel):
        return {"time": self.time, "position_error": self.position,
                "orientation_error": self.angle}[channel]  # fmt: skip

    def _replace(self, **changes):
        fields = {"time": self.time, "position": self.position, "angle": self.angle,
                  "complete": self.complete} | changes  # fmt: skip
        return _Record(**fields)


@pytest.mark.parametrize(("arguments", "message"), [
    (["--tune", "--change", "period"], "does not combine with --change period"),
    (["--keep", "KL", "--delay-region"], "does not combine with --delay-region"),
    (["--keep", "kx"], "unknown gain block 'kx'"),
    (["--settle", "0"], "argument --settle: '0' is not a settling time in s; valid: numbers in"),
    (["--damping-ratio", "1.5"], "valid: numbers in (0, 1]"),
])  # fmt: skip
def test_the_tuned_design_refuses_what_it_does_not_combine_with_in_one_line(
    arguments, message, tmp_path, capsys
):
    output = tmp_path / "x.toml"
    assert main(["design", "sixdof_basic", "-q", "-o", str(output), *arguments]) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert not output.exists()


def test_a_moving_target_is_designed_and_the_first_of_the_runs_to_settle_is_written():
    # planar_case1: a 10 s straight line, no error at the start (the prediction is the decay
    # alone). Whichever candidate is written, it is the first to settle of those that keep
    # μ ≤ 2m and the torques, and the written file runs as the design's run did (the same
    # steps, the same settling time: the same scenario).
    from gjmctl.design import design_scenario
    from gjmctl.design.trials import trial
    from gjmctl.design.tuned import tuned_suggestion

    suggestion = tuned_suggestion(design_scenario("planar_case1"))
    candidates = [suggestion.tuned, suggestion.uniform, suggestion.own]
    fitting = [c for c in candidates if c is not None and c.keeps(0.8, suggestion.limits)]
    assert any(candidate is suggestion.run for candidate in fitting)
    assert suggestion.run.settling_time == min(c.settling_time for c in fitting)
    again = trial(suggestion.scenario)
    assert again.settling_time == suggestion.run.settling_time
    assert again.peak_damping_margin <= 1.6 * (1 + 1e-9)


def _trial(scenario=None, mu=1.0, torque=(1.0, 1.0), joints=(), complete=True, settle=1.0):
    """A run's measures, made up (the corrections read no more of a run)."""
    from gjmctl.design.trials import Trial

    status = "complete" if complete else "diverged"
    return Trial(scenario, np.zeros(1), np.zeros((1, 1)), mu, np.asarray(torque), 0.0, settle,
                 (0.0, 0.0), tuple(joints), status, complete)  # fmt: skip


def test_the_tuned_gains_move_toward_the_scaling_just_far_enough_to_keep_the_joint_limits():
    # A made-up run leaves joint "j" for λ < 0.3 (λ = 0 the tuned factors, 1 the uniform
    # scaling's): three bisection runs end at λ = 0.375, the nearest that keeps it; where no
    # run keeps it, the tuned factors and run come back as they were.
    from gjmctl.design.adjust import toward

    setup, start = _setup()
    blocks = gain_blocks(setup.controller, parse_scenario(SIXDOF).controller,
                         start.reduced_inertia, 0.01)  # fmt: skip
    limits = Limits(0.01, 0.0, 0.8, np.full(2, 10.0), np.zeros((2, 2)), 1.0)
    tuned, scale = np.full(8, 4.0), 0.5
    target = blocks.scaled(np.ones(8), scale)
    tried = []

    def candidate(factors):
        share = float(np.log(factors[2] / tuned[2]) / np.log(target[2] / tuned[2]))  # λ
        tried.append(share)
        return _trial(joints=("j",) if share < 0.3 else ())

    factors, run = toward(blocks, limits, (tuned, _trial(joints=("j",))), scale, (), candidate)
    assert tried == pytest.approx([0.5, 0.25, 0.375])
    assert np.allclose(factors, np.exp(0.625 * np.log(tuned) + 0.375 * np.log(target)))
    assert run.joint_limits == ()
    kept = _trial(joints=("j",))
    assert (
        toward(blocks, limits, (tuned, kept), scale, (), lambda f: _trial(joints=("j",)))[1] is kept
    )


def test_gains_over_the_margin_or_a_torque_limit_are_scaled_back_by_what_the_run_showed():
    # μ is linear in a common scale along the same motion, the torques about quadratic: a run
    # at μ 3.2 is scaled by 1.6(1 − 10⁻³)/3.2, one at 4 times a torque limit by (1 − 10⁻³)/2;
    # a run that diverged halves the gains; a run inside both is kept.
    from gjmctl.design.adjust import AIM, within_limits

    setup, start = _setup()
    blocks = gain_blocks(setup.controller, parse_scenario(SIXDOF).controller,
                         start.reduced_inertia, 0.01)  # fmt: skip
    limits = Limits(0.01, 0.0, 0.8, np.full(2, 10.0), np.zeros((2, 2)), 1.0)
    runs = iter([_trial(complete=False), _trial(mu=3.2), _trial(torque=(40.0, 1.0)), _trial()])
    scales = []

    def candidate(factors):
        scales.append(factors[2])
        return next(runs)

    factors, run = within_limits(blocks, limits, np.ones(8), next(runs), candidate)
    assert scales == pytest.approx(
        [0.5, 0.5 * 1.6 * (1 - AIM) / 3.2, 0.5 * 1.6 * (1 - AIM) / 3.2 * (1 - AIM) / 2.0]
    )
    assert run.keeps(0.8, limits.torque_limits) and factors[2] == pytest.approx(scales[-1])


def test_the_simplex_finds_the_minimum_of_a_kinked_cost():
    # max(|x − 1|, 2|y + 0.5|) + 0.1 (x + y): at (1 − a, −0.5 − b), a, b ≥ 0, the cost is
    # max(a, 2b) − 0.1 (a + b) + 0.05 ≥ 0.05 (max(a, 2b) ≥ (a + b)/1.5), and moving up or
    # right costs more: the minimum is 0.05 at (1, −0.5), a vertex of two kinks.
    from gjmctl.design.simplex import nelder_mead

    def cost(point):
        x, y = point
        return max(abs(x - 1.0), 2.0 * abs(y + 0.5)) + 0.1 * (x + y)

    found = nelder_mead(cost, np.array([3.0, 2.0]), 1.0, 400, size=1e-7, spread=1e-10)
    assert np.allclose(found, [1.0, -0.5], atol=1e-5)  # to the stopping size's order
    assert cost(found) == pytest.approx(0.05, abs=1e-5)
