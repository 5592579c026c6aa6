"""Velocity servos with a torque behind them (gjmctl/torque_servo.py).

Checked against what holds independently of the drive model: on a joint whose reduced
inertia is the same at every angle (tests/fixtures/urdf/pivot.urdf, H* = 10.578 kg·m²
from the closed form, c* = 0) the sampled loop is linear and its rate at the samples is the
first-order servo's, c + (θ̇₀ − c) e^(−t/T_s'); on any arm the drives' held torques do work
equal to the kinetic energy gained (held over each sample: τᵀΔθ), momentum stays where it
was, and no torque exceeds its limit.
"""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.exceptions import ModelError, ScenarioError
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.servo_plant import VelocityServoPlant
from gjmctl.torque_servo import TorqueServoPlant, one_robot

FIXTURES = Path(__file__).parent / "fixtures"
#: The plant's local error bound per RK4 step (its tolerance) [rad/s]: the rates here are
#: integrated over at most 100 steps of a motion whose joint rate is linear in time.
RATE_TOLERANCE = 1e-10


def drives(robot, time_constant: float, sample: float, limit: float) -> TorqueServoPlant:
    held = TorquePlant(robot, max_step=sample, tolerance=1e-12)
    limits = np.full(robot.n, limit)
    return TorqueServoPlant(held, robot.model, time_constant, sample, limits, one_robot)


def start(robot, theta, theta_dot=None) -> PlantState:
    state = robot.state(np.asarray(theta, dtype=float), theta_dot)
    return PlantState(state.q, state.v)


def kinetic_energy(robot, state: PlantState) -> float:
    return robot.state_from_qv(state.q, state.v).kinetic_energy


def test_a_joint_of_constant_inertia_follows_the_first_order_servo_at_the_samples() -> None:
    robot = gjmctl.load_robot(FIXTURES / "urdf" / "pivot.urdf")
    plant = drives(robot, time_constant=0.002, sample=0.0005, limit=1e6)
    state, command = start(robot, [0.4], [0.3]), np.array([1.2])
    for sample in range(1, 41):  # 20 ms: ten time constants, one sample per call
        state = plant.advance(state, command, 0.0005)
        expected = 1.2 + (0.3 - 1.2) * math.exp(-sample * 0.0005 / 0.002)
        assert state.v[6] == pytest.approx(expected, abs=RATE_TOLERANCE)
    # its first torque was g H* (c - θ̇₀): H* from the closed form, c* = 0
    mu = 100.0 * 10.0 / 110.0
    arm = 2.0 + mu * 1.5**2
    inertia = arm * 20.0 / (20.0 + arm)
    rate = -math.expm1(-0.25) / 0.0005
    first = plant.torque(start(robot, [0.4], [0.3]), command)
    assert first[0] == pytest.approx(rate * inertia * (1.2 - 0.3), rel=1e-12)


def test_on_a_coupled_arm_the_drives_converge_to_the_first_order_servo_at_order_one() -> None:
    # planar3, 20 rate commands of 1 ms: the drives' rates at each T1 against those of the
    # (independently integrated, compiled) first-order servo plant of the same time constant.
    robot = gjmctl.load_robot("planar3")
    phases = np.outer(np.arange(20), [0.3, 0.5, 0.7]) + np.array([0.0, 1.0, 2.0])
    commands = 0.3 * np.sin(phases)
    lag = VelocityServoPlant(robot, time_constant=0.0005, tolerance=1e-12)
    state, reference = start(robot, [-0.8, 1.5, 0.8]), []
    for command in commands:
        state = lag.advance(state, command, 0.001)
        reference.append(state.v[6:])
    errors = []
    for sample in (0.0005 / 4, 0.0005 / 8, 0.0005 / 16):
        plant, state = drives(robot, 0.0005, sample, 1e9), start(robot, [-0.8, 1.5, 0.8])
        rates = []
        for command in commands:
            state = plant.advance(state, command, 0.001)
            rates.append(state.v[6:])
        errors.append(np.abs(np.array(rates) - reference).max())
    assert errors[0] < 2e-5 * np.abs(reference).max()  # close already at T_s = T_s'/4
    ratios = np.array(errors[:-1]) / errors[1:]
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios  # first order in T_s


def test_the_torque_limit_holds_and_is_reached() -> None:
    robot = gjmctl.load_robot("planar3")
    plant = drives(robot, time_constant=0.0005, sample=0.000125, limit=20.0)
    state = start(robot, [-0.8, 1.5, 0.8])
    peaks = []
    for _ in range(20):
        state = plant.advance(state, np.array([0.2, -0.3, 0.1]), 0.001)
        peaks.append(plant.period_torques()[0])
    peaks = np.abs(peaks)
    assert peaks.max() == 20.0  # the drives saturate: their 0.2 rad/s steps ask ~4e5 N·m
    assert np.all(peaks <= 20.0)


def test_the_drives_work_is_the_kinetic_energy_gained_and_momentum_stays() -> None:
    robot = gjmctl.load_robot("planar3")  # robot B: H* ≈ 1e3 kg·m², so 0.2 rad/s in 0.5 ms
    plant = drives(robot, time_constant=0.0005, sample=0.000125, limit=1e9)  # takes ~4e5 N·m
    state = first = start(robot, [-0.8, 1.5, 0.8])
    rates = np.array([[0.2, -0.3, 0.1], [-0.1, 0.2, 0.4]])
    for command in rates.repeat(10, axis=0):  # 20 ms
        state = plant.advance(state, command, 0.001)
    gained = kinetic_energy(robot, state) - kinetic_energy(robot, first)
    # Held torques over each sample: the work is τᵀΔθ exactly, to the plant's error.
    assert plant.work == pytest.approx(gained, abs=1e-9 * max(abs(plant.work), 1e-3))
    assert abs(plant.work) > 1e-3  # the drives did work
    momentum = robot.state_from_qv(state.q, state.v).momentum
    assert np.abs(np.concatenate(momentum)).max() < 1e-10  # zero at the start, kept


def test_switched_off_drives_give_no_torque() -> None:
    robot = gjmctl.load_robot("planar3")
    plant = drives(robot, time_constant=0.0005, sample=0.000125, limit=200.0)
    plant.switch_off(np.array([False, True, False]))
    plant.advance(start(robot, [-0.8, 1.5, 0.8]), np.array([0.2, -0.3, 0.1]), 0.001)
    peak = plant.period_torques()[0]
    assert peak[1] == 0.0 and peak[0] != 0.0 and peak[2] != 0.0


def test_the_plant_pickles_as_its_arguments_and_refuses_a_continuous_joint() -> None:
    robot = gjmctl.load_robot("planar3")
    plant = pickle.loads(pickle.dumps(drives(robot, 0.0005, 0.000125, 200.0)))
    assert plant.time_constant == 0.0005 and plant.servo_period == 0.000125
    assert plant.robot.name == robot.name  # the held-torque plant's, through the drives
    model = pin.Model()  # a base and a continuous joint: cos/sin for one angle
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.addJoint(root, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    with pytest.raises(ModelError, match="one angle per joint"):
        TorqueServoPlant(plant.plant, model, 0.0005, 0.000125, np.ones(1), one_robot)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"simulation.plant": "torque", "simulation.servo": "torque"}, "servo = 'torque' needs"),
        ({"simulation.servo_torque_limit": 10.0}, "servo_torque_limit needs servo = 'torque'"),
        (
            {"simulation.servo": "torque", "simulation.servo_torque_limit": [1.0, 2.0]},
            r"one number or one per joint \(3\), got 2",
        ),
        (
            {"simulation.servo": "torque", "simulation.servo_sample_period": 0.002},
            "longer than rate_period",
        ),
    ],
)
def test_torque_servo_keys_are_checked(overrides, message) -> None:
    scenario = gjmctl.load_scenario("planar_tracking_velocity")
    with pytest.raises(ScenarioError, match=message):  # at the boundary, or on building
        gjmctl.build(scenario.with_overrides(overrides))


def test_the_drive_figure_draws_each_robots_largest_drive_torque(tmp_path) -> None:
    from gjmctl.viz import drive_torques, plot_drive_torques

    short = {"simulation__duration": 0.5, "simulation__servo": "torque"}
    single = gjmctl.run_scenario("planar_tracking_velocity", **short)
    team = gjmctl.run_scenario("coop_velocity", **short)
    torque = np.abs(team["torque_applied"])  # (steps, 9): robots C's three arms of three joints
    peaks = drive_torques(team)
    assert peaks.shape == (len(team["time"]), 3)
    np.testing.assert_array_equal(peaks[:-1], torque[:-1].reshape(-1, 3, 3).max(axis=2))
    assert np.isnan(peaks[-1]).all()  # no period after the last instant
    figure = plot_drive_torques([team, team], ["a", "b"])
    assert len(figure.axes) == 4  # one panel a robot, then ‖e_L‖
    line = figure.axes[1].lines[0]
    np.testing.assert_array_equal(line.get_ydata(), peaks[:, 1])
    figure.savefig(tmp_path / "drives.png")
    with pytest.raises(gjmctl.GjmctlError, match="recorded no drive torque"):
        drive_torques(gjmctl.run_scenario("planar_tracking_velocity", simulation__duration=0.1))
    with pytest.raises(gjmctl.GjmctlError, match="robots differ"):
        plot_drive_torques([single, team], ["one", "three"])
    with pytest.raises(gjmctl.GjmctlError, match="one label a run"):
        plot_drive_torques([single], [])


def test_a_team_on_drives_takes_no_object_wrench() -> None:
    scenario = gjmctl.load_scenario("coop_velocity")
    drives = {"simulation.servo": "torque", "coop.object_wrench": [0.0, 0.0, 0.0, 0.0, 0.0, 5.0]}
    with pytest.raises(ScenarioError, match="object_wrench needs servo = 'kinematic'"):
        gjmctl.build(scenario.with_overrides(drives))
