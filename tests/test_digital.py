"""Digital-control effects of the ``[digital]`` section (docs/theory.md#digital-effects).

Delay and actuator limits, each against something the loop does not compute:

* a whole delay against a hand-made controller that returns the command of
  the previous instant, run without any ``[digital]`` key: bit for bit, since
  the plant receives the same numbers in the same order;
* a fractional delay against a hand-written loop of the held-torque plant
  (each period held in two parts) and, on ideal velocity servos with T1 = T,
  against the explicit joint motion: θ((k+1)T) − θ(kT) is the sum of the held
  rates times their parts of T (exact for piecewise-constant rates, so only
  rounding: 1e-12 rad);
* torque and rate limits: applied = clip(commanded) elementwise, exactly, and
  the plant's rates under ideal servos never above the rate limit.

Runs are short (0.3–1 s simulated) to keep this file within a few seconds.
"""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from gjmctl.control.base import Controller, ControlOutput
from gjmctl.sim.digital import DelayLine

#: Robot A with half the paper's dampings: μ ≈ 0.63 < 1, so one period of delay is stable.
GENTLE = {
    "simulation.duration": 1.0,
    "controller.KL": [150.0, 75.0, 300.0],
    "controller.KA": [5.0, 5.0, 25.0],
}


def _setup(name: str, *tables: dict):
    scenario = gjmctl.load_scenario(name).with_overrides(
        {k: v for t in tables for k, v in t.items()}
    )
    return gjmctl.build(scenario)


class PreviousCommand(Controller):
    """The wrapped law's command of the previous instant (zero at the first): a delay of T."""

    def __init__(self, law: Controller) -> None:
        self.law = law
        self.previous: np.ndarray | None = None

    def command(self, state, target) -> ControlOutput:
        torque = self.law.command(state, target).torque
        held = np.zeros_like(torque) if self.previous is None else self.previous
        self.previous = torque
        return ControlOutput(held)


def test_the_delay_line_holds_each_command_d_periods_later():
    # d = 1.25: the command of period i is held for the last 3/4 of period i+1 and the
    # first 1/4 of period i+2; before any command, the "before" value.
    line = DelayLine(1.25, [np.zeros(1)])
    held = [line.push([np.array([float(i + 1)])]) for i in range(4)]
    parts = [[(part, float(c[0][0])) for part, c in period] for period in held]
    assert parts == [
        [(0.25, 0.0), (0.75, 0.0)],
        [(0.25, 0.0), (0.75, 1.0)],
        [(0.25, 1.0), (0.75, 2.0)],
        [(0.25, 2.0), (0.75, 3.0)],
    ]


def test_a_whole_period_of_delay_is_the_hand_made_delayed_controller_bit_for_bit():
    delayed = gjmctl.run(_setup("sixdof_basic", GENTLE, {"digital.delay": 1.0}))
    plain = _setup("sixdof_basic", GENTLE)
    hand = gjmctl.run(plain.with_controller(PreviousCommand(plain.controller)))
    assert np.array_equal(delayed["q"], hand["q"])
    assert np.array_equal(delayed["torque_applied"], hand["torque_applied"], equal_nan=True)
    # The record: applied at (k+1)T is what was computed at kT (none at the start).
    applied, command = delayed["torque_applied"], delayed["torque_command"]
    assert np.array_equal(applied[1:-1], command[:-2])
    assert np.array_equal(applied[0], np.zeros(6))
    assert delayed.meta["digital"]["delay"] == 1.0


@pytest.mark.parametrize("delay", [0.5, 1.5])
def test_a_fractional_delay_holds_two_commands_in_each_period(delay):
    setup = _setup("sixdof_basic", GENTLE, {"simulation.duration": 0.3, "digital.delay": delay})
    record = gjmctl.run(setup)
    # The same closed loop by hand: u_k computed at kT from the true state; over period j
    # the plant holds u_(j-m-1) for f T, then u_(j-m) (m whole periods, fraction f).
    plain = _setup("sixdof_basic", GENTLE, {"simulation.duration": 0.3})
    law, plant, robot = plain.controller, plain.plant, plain.robot
    whole, fraction, period = int(delay), delay - int(delay), plain.period
    state, history = plain.initial, [np.zeros(6)] * (whole + 1)
    for k in range(record.steps - 1):
        measured = robot.dynamics.state(state.q, state.v)
        history.append(law.command(measured, plain.trajectory.target(k * period)).torque)
        state = plant.advance(state, history[-whole - 2], fraction * period)
        state = plant.advance(state, history[-whole - 1], (1.0 - fraction) * period)
        # Tolerance: rounding only (the same plant steps; measured 0 here).
        np.testing.assert_allclose(record["q"][k + 1], state.q, rtol=0, atol=1e-12)
    assert np.array_equal(
        record["torque_applied"][whole:-1], record["torque_command"][: -whole - 1]
    )


def test_applied_torque_is_the_clipped_command_and_never_above_the_limit():
    limits = [40.0, 60.0, 30.0, 5.0, 5.0, 2.0]
    record = gjmctl.run_scenario(
        "sixdof_basic", simulation__duration=1.0, digital__torque_limit=limits
    )
    command, applied = record["torque_command"][:-1], record["torque_applied"][:-1]
    assert np.array_equal(applied, np.clip(command, -np.array(limits), limits))
    assert np.all(np.abs(applied) <= limits)
    assert np.any(np.abs(command) > limits)  # the limits did act (commanded up to 92 N·m)
    assert record.meta["digital"]["torque_limit"] == limits


def test_servo_rates_are_delayed_clipped_and_integrated_exactly():
    # Ideal servos, T1 = T: over period j the joints move at u_(j-1) for T/2, then u_j
    # (d = 1/2), u the clipped rate commands; the plant's θ̇ at (j+1)T is u_j.
    limit = 0.01  # rad/s: below the commanded peak of 0.018 rad/s in this first second
    record = gjmctl.run_scenario(
        "planar_tracking_velocity_once",
        simulation__duration=1.0,
        digital__delay=0.5,
        digital__rate_limit=limit,
    )
    commanded = record["rate_command"][:-1]
    applied = np.clip(commanded, -limit, limit)
    assert np.any(np.abs(commanded) > limit)
    theta, rates, period = record["q"][:, 7:], record["theta_dot"], record.meta["period"]
    # Tolerance: rounding of the RK4 sums of constant rates (measured ~1e-16).
    np.testing.assert_allclose(rates[1:], applied, rtol=0, atol=1e-12)
    before = np.vstack([rates[:1], applied[:-1]])  # until the first command: θ̇(0)
    steps = period * (0.5 * before + 0.5 * applied)
    np.testing.assert_allclose(np.diff(theta, axis=0), steps, rtol=0, atol=1e-12)
    assert np.all(np.abs(rates[1:]) <= limit)
