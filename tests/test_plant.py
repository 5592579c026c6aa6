"""The plants: Theorem 1 on the discrete model (7), and the plants against each other."""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot_named

import gjmctl.plant
from gjmctl._native import HeldTorqueRK4
from gjmctl.exceptions import ModelError
from gjmctl.plant import DiscreteModelPlant, PlantState, TorquePlant, rk4_step
from gjmctl.sim import run_scenario
from gjmctl.sim.spec import parse_scenario

THEOREM_1 = """
[robot]
model = "planar3"
[initial]
theta = [-0.8, 1.5, 0.8]
[target]
theta = [-0.6, 1.2, 1.0]
[controller]
law = "transpose"
kL = 5e4
kA = 5e4
KL = [5e3, 5e3]
KA = 5e3
[simulation]
period = 0.01
duration = 6.0
plant = "discrete_model"
"""


def test_theorem_1_lyapunov_never_increases_on_the_discrete_model():
    """τ ≡ τ_d of (18), no saturation: ΔW(k) ≤ 0 at every step and the state converges.

    Measured: max ΔW = −2e-16 J (W from 4753 J down to 1e-14 J); the bound
    allows rounding of W's largest term, 1e-12 · W(0).
    """
    record = run_scenario(parse_scenario(THEOREM_1))
    lyapunov = record["lyapunov"]
    assert np.diff(lyapunov).max() <= 1e-12 * lyapunov[0]
    assert lyapunov[-1] < 1e-10 * lyapunov[0]
    assert np.linalg.norm(record["position_error"][-1]) < 1e-8
    assert np.abs(record["theta_dot"][-1]).max() < 1e-8


def test_the_held_torque_plant_lets_w_rise_a_little():
    """Reported, not a theorem: on the plant of record W may rise by O(T) between samples."""
    record = run_scenario(parse_scenario(THEOREM_1), simulation__plant="torque")
    rises = np.diff(record["lyapunov"])
    assert 0 < rises.max() < 1e-3 * record["lyapunov"][0]  # measured +1.0 J of 4753 J
    assert record["lyapunov"][-1] < 1e-10 * record["lyapunov"][0]


def open_loop(plant_step, period: float, duration: float = 1.0) -> PlantState:
    """Apply τ(t) = 20 sin(t·[1, 2, 3]) N·m, sampled and held at ``period``, from rest."""
    robot = robot_named("planar3")
    start = robot.state(np.array([-0.8, 1.5, 0.8]))
    state = PlantState(start.q.copy(), start.v.copy())
    for k in range(round(duration / period)):
        state = plant_step(state, 20.0 * np.sin(k * period * np.array([1.0, 2.0, 3.0])), period)
    return state


def torque_plant_step(max_step: float, adaptive: bool = True):
    plant = TorquePlant(robot_named("planar3"), max_step=max_step, adaptive=adaptive)
    return plant.advance


def discrete_model_step(state, torque, period):
    plant = DiscreteModelPlant(robot_named("planar3"))
    return plant.advance(state, lambda _: torque, period)


def test_the_discrete_model_agrees_with_the_full_plant_to_first_order_in_t():
    gaps = []
    for period in (0.02, 0.01):
        full = open_loop(torque_plant_step(period / 10), period)
        model = open_loop(discrete_model_step, period)
        gaps.append(np.abs(full.v[6:] - model.v[6:]).max())
    assert gaps[0] / gaps[1] == pytest.approx(2.0, rel=0.1)  # O(T): halving T halves the gap
    assert gaps[1] < 1e-2 * np.abs(open_loop(torque_plant_step(1e-3), 0.01).v[6:]).max()


def test_the_full_plant_agrees_with_itself_at_half_the_step():
    """Fixed-step RK4 is fourth order: halving the step shrinks the difference ~16×."""
    coarse, fine, finer = (
        open_loop(torque_plant_step(h, adaptive=False), 0.01) for h in (0.01, 0.005, 0.0025)
    )
    first = np.abs(coarse.v - fine.v).max()
    second = np.abs(fine.v - finer.v).max()
    assert first < 1e-8
    assert 10 < first / second < 22


@pytest.mark.parametrize("name", ["sixdof", "planar3", "panda"])
def test_the_compiled_loop_is_rk4_step_on_pin_aba(name):
    """TorquePlant's compiled loop against plant.rk4_step driving pin.aba from Python.

    The same stages in the same order; the only difference is that the C++ ABA
    is compiled here and pin's in libpinocchio (measured after 8 steps: 2e-16
    to 1.5e-14 relative, panda the largest). 1e-12 relative leaves room for that
    rounding on other compilers; any real difference in the stages would be
    O(step) = 1e-3.
    """
    robot = robot_named(name)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(7)
    q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
    v = rng.uniform(-1.0, 1.0, model.nv)
    torque = rng.uniform(-5.0, 5.0, robot.n)
    force = np.concatenate([np.zeros(6), torque])
    plant = TorquePlant(robot, max_step=0.0025, adaptive=False)
    compiled = plant.advance(PlantState(q, v), torque, 0.02)
    python = PlantState(q, v)
    for _ in range(8):
        python = rk4_step(model, *python, 0.0025, lambda q, v: pin.aba(model, data, q, v, force))
    scale = np.abs(python.v).max()
    assert np.abs(compiled.v - python.v).max() < 1e-12 * scale
    assert np.abs(pin.difference(model, compiled.q, python.q)).max() < 1e-12
    assert np.abs(compiled.v - v).max() > 1e-3 * scale  # the state did move


def test_the_compiled_loop_checks_sizes():
    plant = TorquePlant(robot_named("planar3"))
    state = plant.robot.state(np.array([-0.8, 1.5, 0.8]))
    with pytest.raises(ValueError, match="v has 5 entries, expected 9"):
        plant.loop.advance(state.q, state.v[:5], np.zeros(3), 0.01, 1)
    with pytest.raises(ValueError, match="torque has 9 entries, expected 3"):
        plant.loop.advance(state.q, state.v, np.zeros(9), 0.01, 1)
    with pytest.raises(ValueError, match="steps must be at least 1"):
        plant.loop.advance(state.q, state.v, np.zeros(3), 0.01, 0)


def test_a_compiled_loop_that_disagrees_with_pinocchio_is_refused(monkeypatch):
    """What a gjmctl built against another Pinocchio would do: a clear ModelError at once."""

    class Skewed(HeldTorqueRK4):
        def acceleration(self, q, v, torque):
            return super().acceleration(q, v, torque) * (1.0 + 1e-6)

    monkeypatch.setattr(gjmctl.plant, "HeldTorqueRK4", Skewed)
    with pytest.raises(ModelError, match=r"disagrees with pin\.aba .* 'planar3'.*reinstall"):
        TorquePlant(robot_named("planar3"))


def test_a_torque_plant_pickles():
    """For process pools and Dask workers: the copy rebuilds its compiled loop, steps the same."""
    plant = TorquePlant(robot_named("planar3"), max_step=0.0025)
    copy = pickle.loads(pickle.dumps(plant))
    start = plant.robot.state(np.array([-0.8, 1.5, 0.8]), np.array([0.1, -0.2, 0.3]))
    state = PlantState(start.q, start.v)
    torque = np.array([1.0, -2.0, 0.5])
    assert copy.max_step == plant.max_step
    np.testing.assert_array_equal(
        copy.advance(state, torque, 0.01).v, plant.advance(state, torque, 0.01).v
    )
