"""The plants' error-controlled steps (gjmctl.integrator, native/step_control.hpp).

Problem (as in tests/test_integrator.py): robot A from a random pose with joint rates and
a base twist of its own, so that the base rotates in 3-D; joint torques held over 1 s.
Each check stands against a reference the error control does not make:

* the embedded estimate is fourth power in the step: its ratio per halving of h, from
  0.1 s to 0.0125 s, within 15 % of 16 (measured 16.2, 16.1, 16.1); and it bounds the
  local error of the step it accepts (which is fourth order: measured 6.5–48× below it
  at these steps, against 64 steps of a sixty-fourth);
* tolerance proportionality: the error at the end, against fixed steps of 1/4096 s (their
  own error ~3e-15 by their order), lies between 0.1 and 1 × the tolerance for tolerances
  1e-8 … 1e-12 (measured 0.47–0.48), with 10^(1/4) = 1.78× the steps per decade (±10 %);
* an interval whose estimates never exceed the tolerance is the fixed-step grid (rounding
  of the interval's rest, a few ulps: below 1e-14 of the state);
* the compiled loops and the Python ones take the same decisions on the same problem (the
  same counts of accepted and rejected steps) and agree to 1e-12 of the state, the
  rounding of the stages (tests/test_integrator.py): the held-torque loop, the servo loop
  (first-order servos) and the cooperative servo loop (with an object wrench);
* a torque no tolerance can follow (1e13 N·m) gives up on the interval after the step
  floor, in fixed steps, counted, without a hang;
* efficiency on ``coop_singular`` (whose motion a 10 ms fixed step does not follow): the
  error-controlled plant keeps the momentum within 1e-8 with fewer steps than a fixed
  step needs for the same (the fixed step with about as many steps drifts more).

The rule's arithmetic is a property test: for any step and estimate the next step stays
within [0.2, 5]× and shrinks after a rejection; the equal split covers the interval with
no step above the bound.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import gjmctl
from gjmctl.coop.plant import PythonCoopServoRK4
from gjmctl.integrator import (
    GROWTH,
    SHRINK,
    Compensation,
    StepControl,
    equal_steps,
    integrate_interval,
    lie_rk4_pair,
    lie_rk4_step,
    next_step,
)
from gjmctl.native import compiled, model_arrays
from gjmctl.plant import PythonHeldTorqueRK4
from gjmctl.servo_plant import PythonServoRK4
from tests.conftest import robot_named

needs_compiled = pytest.mark.skipif(compiled is None, reason="gjmctl._native is not built")

DURATION = 1.0  # [s]
REFERENCE_STEPS = 4096
TOLERANCES = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)


@pytest.fixture(scope="module")
def problem():
    """Robot A, a start with 3-D base rotation, held torques, and the Python loop."""
    robot = robot_named("sixdof")
    rng = np.random.default_rng(1)
    start = robot.state(rng.uniform(-1.0, 1.0, 6), 0.5 * rng.uniform(-1.0, 1.0, 6))
    v = np.array(start.v)
    v[:6] += rng.uniform(-0.3, 0.3, 6)  # a base twist of its own, angular part off-axis
    torque = rng.uniform(-2.0, 2.0, 6)
    return robot, np.array(start.q), v, torque, PythonHeldTorqueRK4(robot.model)


def _error(model, state, reference) -> float:
    """Largest error of (q, v) against the reference, q as pin.difference [m, rad, m/s, rad/s]."""
    return max(
        np.abs(pin.difference(model, reference[0], state[0])).max(),
        np.abs(state[1] - reference[1]).max(),
    )


@pytest.fixture(scope="module")
def reference(problem):
    _, q, v, torque, loop = problem
    return loop.advance(q, v, torque, DURATION / REFERENCE_STEPS, REFERENCE_STEPS)


def test_the_estimate_is_fourth_power_and_bounds_the_accepted_step(problem):
    robot, q, v, torque, loop = problem
    field = loop._field(torque)
    estimates = []
    for step in (0.1, 0.05, 0.025, 0.0125):
        q1, v1, estimate, *_ = lie_rk4_pair(robot.model, q, v, step, field, field(q, v))
        fine_q, fine_v = q, v
        for _ in range(64):
            fine_q, fine_v = lie_rk4_step(robot.model, fine_q, fine_v, step / 64, field)
        assert _error(robot.model, (q1, v1), (fine_q, fine_v)) < estimate
        estimates.append(estimate)
    ratios = np.array(estimates[:-1]) / np.array(estimates[1:])
    assert np.all(np.abs(ratios / 16.0 - 1.0) < 0.15), ratios


def test_the_error_is_proportional_to_the_tolerance(problem, reference):
    robot, q, v, torque, loop = problem
    steps = []
    for tolerance in TOLERANCES:
        *state, _, accepted, rejected, _ = loop.interval(
            q, v, torque, DURATION, DURATION, tolerance, True, DURATION
        )
        error = _error(robot.model, state, reference)
        assert 0.1 * tolerance < error < tolerance, (tolerance, error)
        steps.append(accepted + rejected)
    growth = np.array(steps[1:]) / np.array(steps[:-1])
    assert np.all(np.abs(growth / 10**0.25 - 1.0) < 0.1), steps


def test_without_a_rejection_the_steps_are_the_fixed_grid(problem):
    robot, q, v, torque, loop = problem
    *adaptive, _, accepted, rejected, _ = loop.interval(q, v, torque, 0.2, 0.01, 1.0, True, 0.01)
    fixed = loop.advance(q, v, torque, 0.01, 20)
    assert (accepted, rejected) == (20, 0)
    assert _error(robot.model, adaptive, fixed) < 1e-14 * np.abs(fixed[1]).max()


@needs_compiled
def test_compiled_held_torque_loop_decides_as_the_python_one(problem):
    """A hard interval (torques 50× the problem's, tight tolerance): many rejections."""
    robot, q, v, torque, loop = problem
    native = compiled.HeldTorqueRK4(model_arrays(robot.model))
    arguments = (q, v, 50.0 * torque, 0.5, 0.1, 1e-12, True, 0.1)
    ours, theirs = native.interval(*arguments), loop.interval(*arguments)
    assert ours[3:] == theirs[3:] and theirs[4] > 0  # accepted, rejected, given up; it rejected
    assert ours[2] == pytest.approx(theirs[2], rel=1e-9)  # the next proposal
    assert _error(robot.model, ours[:2], theirs[:2]) < 1e-12 * np.abs(theirs[1]).max()
    # intervals that start where the last ended carry the compensated sums' lost rounding
    # on, in both: the same arithmetic, so the same numbers (to rounding of the ABA calls)
    states = [ours[:2], theirs[:2]]
    for _ in range(3):
        states = [
            runner.interval(*state, 50.0 * torque, 0.5, 0.1, 1e-12, True, 0.1)[:2]
            for runner, state in zip((native, loop), states, strict=True)
        ]
    assert _error(robot.model, *states) < 1e-12 * np.abs(states[1][1]).max()


@needs_compiled
@pytest.mark.parametrize("time_constant", [0.0, 0.05])
def test_compiled_servo_loop_decides_as_the_python_one(problem, time_constant):
    robot, q, v, _, _ = problem
    native = compiled.ServoRK4(model_arrays(robot.model))
    python = PythonServoRK4(robot.model)
    command = np.array([2.0, -1.5, 2.5, 1.0, -3.0, 1.5])
    arguments = (q, v[6:], command, time_constant, 0.2, 0.05, 1e-12, True, 0.05)
    ours, theirs = native.interval(*arguments), python.interval(*arguments)
    assert ours[3:] == theirs[3:] and theirs[3] > 4  # more steps than the grid of 0.05 s
    np.testing.assert_allclose(ours[0], theirs[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours[1], theirs[1], rtol=0, atol=1e-12)


@needs_compiled
def test_compiled_cooperative_servo_loop_decides_as_the_python_one():
    setup = gjmctl.build(gjmctl.load_scenario("coop_velocity"))
    model = setup.plant.system.model
    native, python = compiled.CoopServoRK4(model_arrays(model)), PythonCoopServoRK4(model)
    rates = 0.5 * np.sin(np.arange(model.nv - 6) + 1.0)
    wrench = np.array([2.0, -1.0, 0.5, 0.3, 0.2, -0.4])
    q, v = setup.initial
    arguments = (q, v, rates, wrench, 0.1, 0.05, 1e-13, True, 0.05)
    ours, theirs = native.interval(*arguments), python.interval(*arguments)
    assert ours[3:] == theirs[3:] and theirs[3] > 2
    np.testing.assert_allclose(ours[0], theirs[0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours[1], theirs[1], rtol=0, atol=1e-12)


def test_a_motion_past_every_tolerance_gives_up_in_fixed_steps(problem):
    robot, q, v, _, loop = problem
    torque = np.full(6, 1e13)  # singularity_inverse's second torque is 1.9e13 N·m
    ends: list = []
    control = StepControl(0.01, 1e-13)
    state = integrate_interval(robot.model, q, v, 0.01, loop._field(torque), control, 0.01, ends)
    count = state[2]
    assert count.gave_up == 1 and count.proposal == 0.01
    assert math.isclose(ends[-1][0], 0.01, rel_tol=1e-12)  # the interval's end, met
    rates = state[1][6:]
    assert not np.isfinite(rates).all() or np.abs(rates).max() > 1e3  # for the divergence check


def test_coop_singular_keeps_its_momentum_with_fewer_steps_than_a_fixed_step():
    """The bundled 15 s: the error control's steps against the fixed step's (module doc)."""
    adaptive = gjmctl.run_scenario("coop_singular")
    steps = adaptive.meta["plant_steps"]["accepted"] + adaptive.meta["plant_steps"]["rejected"]
    share = round(steps / 1500)  # as many steps a period, equal
    fixed = gjmctl.run_scenario(
        "coop_singular",
        simulation__integrator="fixed",
        simulation__max_step=0.01 / share,
        simulation__momentum_drift=1.0,  # measured, not stopped
    )

    def drift(record) -> float:
        moved = [record[c] - record[c][0] for c in ("momentum_linear", "momentum_angular")]
        return max(float(np.abs(m).max()) for m in moved)

    assert drift(adaptive) < 1e-8  # [kg·m/s, kg·m²/s]
    assert drift(fixed) > 2.0 * drift(adaptive)
    assert fixed.meta["plant_steps"]["accepted"] >= 0.9 * steps


@given(
    step=st.floats(1e-9, 1.0),
    ratio=st.one_of(st.just(0.0), st.floats(1e-30, 1e30)),
)
def test_the_next_step_stays_within_its_bounds(step: float, ratio: float) -> None:
    following = next_step(step, ratio)
    assert SHRINK * step * (1 - 1e-15) <= following <= GROWTH * step * (1 + 1e-15)
    if ratio > 1.0:
        assert following < step  # a rejected step is tried shorter


@given(duration=st.floats(1e-6, 10.0), longest=st.floats(1e-6, 10.0))
def test_equal_steps_cover_the_interval_and_respect_the_bound(duration, longest) -> None:
    steps = equal_steps(duration, longest)
    assert steps >= 1
    assert duration / steps <= longest * (1 + 1e-8)
    assert steps == 1 or duration / (steps - 1) > longest * (1 - 1e-8)  # no more than needed


def test_compensated_sums_lose_no_rounding_where_plain_ones_lose_much() -> None:
    """A free flyer and one revolute joint moving at constant rates, 20 000 equal steps of
    an increment that does not round evenly: the compensated sum of the angle and of x (what
    Compensation keeps) is the exact sum of the increments (math.fsum) to two ulps, carried
    across intervals that start where the last ended; the plain sum is off by hundreds."""
    robot = robot_named("planar3")
    model = pin.buildModelFromXML(robot.urdf_xml, pin.JointModelFreeFlyer())
    joint = model.idx_qs[2]
    rate = np.zeros(model.nv)
    rate[model.idx_vs[2]] = 0.1  # the first arm joint turns at 0.1 rad/s
    gain = np.full(3, 0.3)  # x grows at 0.3 a second

    def field(q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return rate, gain

    step, steps, intervals = 2.0**-12, 1000, 20  # a binary step: every step exactly `step`
    control = StepControl(step, 1.0, True)  # never rejects, never longer than `step`
    compensation = Compensation(model)
    ends = {}
    for kept in (compensation, None):
        q, x = pin.neutral(model), np.full(3, 100.0)
        q[joint] = 100.0  # far from zero: each plain sum rounds off the same low bits
        for _ in range(intervals):
            q, x, _ = integrate_interval(model, q, x, steps * step, field, control, step,
                                         compensation=kept)  # fmt: skip
        ends[kept is None] = q[joint], x[0]
    # each step's increments as the stages make them: Θ = (K₁ + 2K₂ + 2K₃ + K₄)/6
    k = step * 0.1
    turn = (k + 2.0 * k + 2.0 * k + k) / 6.0
    rise = step / 6.0 * (0.3 + 2.0 * 0.3 + 2.0 * 0.3 + 0.3)
    total = steps * intervals
    exact = (math.fsum([100.0] + [turn] * total), math.fsum([100.0] + [rise] * total))
    for value, truth in zip(ends[False], exact, strict=True):
        assert abs(value - truth) <= 2 * math.ulp(truth)  # Kahan's bound: 2ε|Σ|
    assert abs(ends[True][0] - exact[0]) > 100 * math.ulp(exact[0])
    assert abs(ends[True][1] - exact[1]) > 100 * math.ulp(exact[1])
