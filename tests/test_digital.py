"""Digital-control effects of the ``[digital]`` section (docs/theory.md#digital-effects).

Each effect against something the loop does not compute:

* a whole delay against a hand-made controller that returns the command of
  the previous instant, run without any ``[digital]`` key: bit for bit, since
  the plant receives the same numbers in the same order;
* a fractional delay against a hand-written loop of the held-torque plant
  (each period held in two parts) and, on ideal velocity servos with T1 = T,
  against the explicit joint motion: θ((k+1)T) − θ(kT) is the sum of the held
  rates times their parts of T (exact for piecewise-constant rates, so only
  rounding: 1e-12 rad);
* torque and rate limits: applied = clip(commanded) elementwise, exactly, and
  the plant's rates under ideal servos never above the rate limit;
* noise: the same seed gives the same record bit for bit (twice in this
  process, rebuilt, and in a second process), another seed another record; the
  measured-minus-true angles have the sample statistics of σ; the RMS error
  at rest grows as σ (log-log slope 1 ± 20 % over a decade, 8 seeds per σ);
* quantization: every angle the controller sees is a whole number of encoder
  steps, within half a step of the truth, and its J* and frame pose are those
  of the corrupted q (an independent ``state_from_qv`` build);
* cooperative torque and servo runs with every key; the bad values named.

Runs are short (0.2–3 s simulated) to keep this file within a few seconds.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib

import numpy as np
import pytest
import tomli_w

import gjmctl
from gjmctl.control.base import Controller, ControlOutput
from gjmctl.exceptions import ScenarioError
from gjmctl.record_schema import DIGITAL_CHANNELS
from gjmctl.sim.digital import DelayLine
from gjmctl.sim.spec import parse_scenario
from gjmctl.sim.values import axis_values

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


def test_every_key_off_is_the_ideal_loop_bit_for_bit():
    plain = gjmctl.run_scenario("sixdof_basic", simulation__duration=0.5)
    off = gjmctl.run_scenario(
        "sixdof_basic", simulation__duration=0.5, digital__delay=0.0, digital__theta_noise=0.0
    )
    assert set(off.channels) == set(plain.channels)
    for name in plain.channels:
        assert np.array_equal(off[name], plain[name], equal_nan=True), name
    assert off.meta["digital"] == plain.meta["digital"]
    assert plain.meta["digital"]["delay"] == 0.0 and plain.meta["digital"]["theta_noise"] is None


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


def test_the_run_summary_names_the_applied_torque_where_it_differs():
    """The summary's applied peaks are the record's, at or below the limits; none on servos."""
    limits = np.array([40.0, 60.0, 30.0, 5.0, 5.0, 2.0])
    limited = gjmctl.summarize(
        gjmctl.run_scenario("sixdof_basic", simulation__duration=0.5, digital__torque_limit=limits)
    )
    assert np.all(limited.peak_applied_torque <= limits)
    assert np.any(limited.peak_torque > limits)
    assert "applied" in limited.lines()[1]
    plain = gjmctl.summarize(gjmctl.run_scenario("sixdof_basic", simulation__duration=0.5))
    np.testing.assert_array_equal(plain.peak_applied_torque, plain.peak_torque)  # held as sent
    assert "applied" not in plain.lines()[1]
    servo = gjmctl.summarize(
        gjmctl.run_scenario("planar_tracking_velocity_once", simulation__duration=0.1)
    )
    assert np.isnan(servo.peak_applied_torque).all()  # the servos receive rates, no torque
    assert "applied" not in servo.lines()[1]


def test_servo_rates_are_delayed_clipped_and_integrated_exactly():
    # Ideal servos, T1 = T: over period j the joints move at u_(j-1) for T/2, then u_j
    # (d = 1/2), u the clipped rate commands; the plant's θ̇ at (j+1)T is u_j.
    limit = 0.01  # rad/s: below the commanded peak of 0.018 rad/s in this first second
    record = gjmctl.run_scenario(
        "planar_tracking_velocity_once",
        simulation__duration=1.0,
        digital__delay=0.5,
        digital__rate_limit=limit,
        digital__theta_dot_noise=1e-4,  # in the commands only: the relations below still hold
        digital__encoder_resolution=1e-5,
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


# Sensors (docs/theory.md#sensor-noise) ------------------------------------------------------

#: Robot A held at its start pose (target = start): the errors are the noise's only.
AT_REST = {
    "simulation.duration": 3.0,
    "target.theta": [-0.5, -1.0, 2.0, 0.0, 0.5707963267948966, 0.0],
}


def _noisy(sigma: float, seed: int) -> gjmctl.RunRecord:
    noise = {"digital.theta_noise": sigma, "digital.theta_dot_noise": sigma, "digital.seed": seed}
    return gjmctl.run(_setup("sixdof_basic", AT_REST, noise))


def test_a_seeded_run_is_reproducible_bit_for_bit_and_seeds_differ(tmp_path):
    noise = {
        "simulation.duration": 0.5,
        "digital.theta_noise": 1e-3,
        "digital.theta_dot_noise": 1e-3,
        "digital.base_pose_noise": [1e-3, 1e-3],
        "digital.base_twist_noise": [1e-3, 1e-3],
        "digital.encoder_resolution": 1e-4,
    }
    setup = _setup("sixdof_basic", noise)
    first, again = gjmctl.run(setup), gjmctl.run(setup)  # the same setup run twice
    rebuilt = gjmctl.run(_setup("sixdof_basic", noise))
    other = gjmctl.run(_setup("sixdof_basic", noise, {"digital.seed": 1}))
    for record in (again, rebuilt):
        for name in ("q", "torque_command", "measured_theta", "measured_theta_dot"):
            assert np.array_equal(first[name], record[name]), name
    assert not np.array_equal(first["measured_theta"], other["measured_theta"])
    assert not np.array_equal(first["q"][-1], other["q"][-1])
    # A second process, from the record's own scenario text: the same numbers.
    path = tmp_path / "noisy.toml"
    path.write_text(first.meta["scenario_text"])
    script = (
        "import sys, numpy as np, gjmctl\n"
        f"r = gjmctl.run_scenario({str(path)!r})\n"
        "sys.stdout.write(r['q'].tobytes().hex())\n"
    )
    out = subprocess.run([sys.executable, "-W", "ignore", "-c", script], capture_output=True)
    assert out.returncode == 0, out.stderr
    assert bytes.fromhex(out.stdout.decode()) == first["q"].tobytes()


def test_the_controller_sees_the_noise_the_record_keeps_the_truth():
    sigma = 1e-3
    record = gjmctl.run(
        _setup("sixdof_basic", {"simulation.duration": 2.0, "digital.theta_noise": sigma})
    )
    seen = record["measured_theta"] - record["q"][:, 7:]
    # 6 joints x 201 samples: the sample σ is within 3/sqrt(2N) ≈ 6 % of σ for N = 1206.
    assert abs(seen.std() / sigma - 1.0) < 0.06
    assert abs(seen.mean()) < 3 * sigma / np.sqrt(seen.size)
    assert np.array_equal(record["measured_theta_dot"], record["theta_dot"])  # no θ̇ noise
    plain = gjmctl.run_scenario("sixdof_basic", simulation__duration=0.1)
    assert set(record.channels) == set(plain.channels) | set(DIGITAL_CHANNELS)


def test_the_rms_error_grows_in_proportion_to_the_noise():
    # Robot A at rest at its target: the position error is the closed loop's answer to the
    # noise, linear for small σ. RMS of ‖e_L‖ over the last 2 s of 3 s, averaged over 8 seeds
    # per σ (different seeds at each σ: the slope measures the statistics, not one sequence
    # scaled). Tolerance: slope 1 ± 20 % (the requirement); measured 1.06 here (1.000 over 64 seeds,
    # 0.89-1.06 over eight blocks of 8, docs/experiments.md#digital-noise).
    sigmas = (1e-4, 1e-3)
    means = []
    for block, sigma in enumerate(sigmas):
        values = []
        for seed in range(8 * block, 8 * block + 8):
            record = _noisy(sigma, seed)
            late = record["time"] >= record["time"][-1] - 2.0
            error = np.linalg.norm(record["position_error"][late], axis=1)
            values.append(np.sqrt(np.mean(error**2)))
        means.append(np.mean(values))
    slope = np.log(means[1] / means[0]) / np.log(sigmas[1] / sigmas[0])
    assert abs(slope - 1.0) < 0.2, slope


class Spy(Controller):
    """The wrapped law, keeping every measurement it was given."""

    def __init__(self, law: Controller) -> None:
        self.law, self.seen = law, []

    def command(self, state, target) -> ControlOutput:
        self.seen.append(state)
        return self.law.command(state, target)


def test_quantized_angles_are_whole_steps_and_the_state_is_built_from_them():
    resolution = [1e-3, 2e-3, 1e-3, 5e-3, 1e-3, 1e-2]
    setup = _setup(
        "sixdof_basic",
        {
            "simulation.duration": 0.3,
            "digital.encoder_resolution": resolution,
            "digital.base_pose_noise": [1e-2, 1e-2],
        },
    )
    spy = Spy(setup.controller)
    record = gjmctl.run(setup.with_controller(spy))
    robot = setup.robot
    for k, state in enumerate(spy.seen):
        steps = state.theta / resolution
        # Tolerance: the rounding of r · round(θ / r) divided by r again.
        np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
        truth = record["q"][k]
        assert np.all(np.abs(state.theta - truth[7:]) <= 0.5 * np.array(resolution) + 1e-15)
        # J*, H* and the frame pose are those of the corrupted q (independent build, checked).
        rebuilt = robot.state_from_qv(state.q, state.v)
        np.testing.assert_allclose(state.gjm, rebuilt.gjm, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            state.frame_pose.position, rebuilt.frame_pose.position, rtol=0, atol=1e-12
        )
        assert 0 < np.abs(state.q[:3] - truth[:3]).max() < 0.1  # σ = 1 cm on the base position
    assert np.array_equal(record["measured_theta"], np.array([s.theta for s in spy.seen]))
    assert record.meta["digital"]["encoder_resolution"] == resolution


def test_cooperative_torque_run_takes_every_key():
    resolution, limit = 1e-3, 200.0
    record = gjmctl.run_scenario(
        "coop_tracking",
        simulation__duration=0.3,
        digital__delay=1.0,
        digital__theta_noise=1e-4,
        digital__theta_dot_noise=1e-4,
        digital__object_pose_noise=[1e-3, 1e-3],
        digital__object_twist_noise=[1e-3, 1e-3],
        digital__encoder_resolution=resolution,
        digital__torque_limit=limit,
    )
    steps = record["measured_theta"] / resolution
    np.testing.assert_allclose(steps, np.round(steps), rtol=0, atol=1e-9)
    command, applied = record["torque_command"], record["torque_applied"]
    assert np.array_equal(applied[1:-1], np.clip(command[:-2], -limit, limit))
    assert np.any(np.abs(command) > limit) and np.all(np.abs(applied[:-1]) <= limit)
    meta = record.meta["digital"]
    assert meta["object_pose_noise"] == [1e-3, 1e-3] and meta["base_pose_noise"] is None
    assert meta["torque_limit"] == [limit] * 9


def test_cooperative_servo_rates_stay_within_their_limit():
    # Ideal servos: the plant's joint rates at (k+1)T are the last held (clipped) command.
    limit = 5e-5  # rad/s: the commands reach 1.2e-4 rad/s in these 0.2 s
    record = gjmctl.run_scenario(
        "coop_velocity",
        simulation__duration=0.2,
        digital__delay=0.5,
        digital__rate_limit=limit,
        digital__object_twist_noise=[1e-4, 1e-4],
    )
    assert np.any(np.abs(record["rate_command"][:-1]) > limit)
    assert np.all(np.abs(record["theta_dot"][1:]) <= limit * (1 + 1e-12))
    assert record.meta["digital"]["delay"] == 0.5


def test_a_sweep_varies_the_seed_as_a_whole_number():
    values = axis_values(gjmctl.load_scenario("sixdof_basic"), "digital.seed", "0,1,2")
    assert values == [0, 1, 2] and all(isinstance(v, int) for v in values)


@pytest.mark.parametrize(
    ("overrides", "words"),
    [
        ({"digital.theta_noise": -1e-3}, "[digital] theta_noise"),
        ({"digital.base_pose_noise": [1e-3, -1.0]}, "[digital] base_pose_noise"),
        ({"digital.base_twist_noise": [1e-3]}, "[digital] base_twist_noise"),
        ({"digital.torque_limit": 0.0}, "[digital] torque_limit"),
        ({"digital.torque_limit": [10.0, -1.0, 1, 1, 1, 1]}, "[digital] torque_limit"),
        ({"digital.torque_limit": [10.0, 10.0]}, "[digital] torque_limit has 2 entries"),
        ({"digital.encoder_resolution": [1e-3] * 7}, "[digital] encoder_resolution has 7"),
        ({"digital.rate_limit": 1.0}, "[digital] rate_limit"),
        ({"digital.object_pose_noise": [1e-3, 1e-3]}, "use base_pose_noise"),
        ({"digital.delay": -1.0}, "[digital] delay"),
        ({"digital.delay": 101.0}, "at most 100"),
        ({"digital.seed": 1.5}, "[digital] seed"),
        ({"simulation.plant": "discrete_model", "digital.delay": 1.0}, "'discrete_model'"),
        ({"simulation.dense_samples": 4, "digital.delay": 0.5}, "dense_samples"),
    ],
)
def test_bad_values_name_the_key(overrides, words):
    data = tomllib.loads(gjmctl.load_scenario("sixdof_basic").text)
    for name, value in overrides.items():
        section, key = name.split(".")
        data.setdefault(section, {})[key] = value
    with pytest.raises(ScenarioError) as caught:  # read as a file is: "[digital] key = ..."
        gjmctl.build(parse_scenario(tomli_w.dumps(data)))
    assert words in str(caught.value)


def test_cooperative_keys_are_refused_where_they_mean_nothing():
    with pytest.raises(ScenarioError, match=r"base_pose_noise.*use object_pose_noise"):
        _setup("coop_tracking", {"digital.base_pose_noise": [1e-3, 1e-3]})
    with pytest.raises(ScenarioError, match=r"torque_limit has 2 entries.*9.*3"):
        _setup("coop_tracking", {"digital.torque_limit": [1.0, 2.0]})


def test_a_robot_that_breaks_down_drops_its_delayed_commands():
    record = gjmctl.run_scenario(
        "coop_singular",
        simulation__duration=0.3,
        coop__faults=[{"robot": 2, "time": 0.2, "mode": "limp"}],
        digital__delay=2.0,
    )
    k = int(np.searchsorted(record["time"], 0.2 - 1e-9))
    command, applied = record["torque_command"][:, 6:], record["torque_applied"][:, 6:]
    assert np.all(np.abs(command[k - 2 : k]) > 0)  # computed before the fault, still delayed
    assert np.array_equal(applied[k:-1], np.zeros_like(applied[k:-1]))
    assert np.array_equal(applied[2:k], command[: k - 2])  # robot 3 before: two periods late
