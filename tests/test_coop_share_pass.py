"""The compiled cooperative parts against their Python references.

* :class:`gjmctl.coop.share_pass.SharePass` (one CRBA, and an RNEA, on robot h's
  branch in C++) against :func:`~gjmctl.coop.distributed.distributed_gjm`,
  :meth:`DistributedLaw.reduced_inertia` and :func:`~gjmctl.coop.two_rate.share_model`;
* ``CoopServoRK4`` against :class:`~gjmctl.coop.plant.PythonCoopServoRK4`;
* :class:`~gjmctl.coop.compiled_servos.CompiledServoPeriod` against the loop's
  Python rounds (``gjmctl.sim.loop._servo_period``) over three periods;
* :class:`~gjmctl.coop.robot_views.RobotViews` against
  :func:`~gjmctl.coop.robot_views.single_robot_states` and
  :func:`~gjmctl.coop.robot_views.robot_momenta`.

Tolerance 1e-12 of each quantity's largest magnitude: the same Pinocchio
algorithms and the same products in the same order, Eigen's instead of
NumPy's, differ by rounding only (measured: ≤ 3e-14 for the share pass, whose
6×6 solves are LU in both but pivoted alike only up to rounding; 2e-15 for
the servo loop; 3e-14 over three periods of the servo rounds, where the
observer divides twist differences by T1 = 1e-3 s).
"""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.coop.compiled_servos import CompiledServoPeriod, compiled_servo_period
from gjmctl.coop.control import DistributedLaw, measure
from gjmctl.coop.distributed import distributed_gjm
from gjmctl.coop.plant import PythonCoopServoRK4, coop_servo_loop
from gjmctl.coop.robot_views import RobotViews, robot_momenta, single_robot_states
from gjmctl.coop.share_pass import SharePass
from gjmctl.coop.two_rate import share_model
from gjmctl.plant import PlantState
from gjmctl.sim import build
from gjmctl.sim.digital import IDEAL
from gjmctl.sim.loop import _servo_period
from gjmctl.sim.spec import load_scenario

pytest.importorskip("gjmctl._native")

RELATIVE = 1e-12  # of each quantity's largest magnitude (module doc)
WRENCH = np.array([30.0, -20.0, 5.0, 2.0, -3.0, 15.0])  # [F; τ] on the object [N, N·m]


def close(actual: np.ndarray, expected: np.ndarray, relative: float = RELATIVE) -> None:
    """``actual`` within ``relative`` of ``expected``'s largest magnitude."""
    expected = np.asarray(expected, dtype=float)
    scale = max(np.abs(expected).max(initial=0.0), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=0.0, atol=relative * scale)


@pytest.fixture(scope="module")
def velocity_setup():
    return build(load_scenario("coop_velocity"))


@pytest.fixture(scope="module")
def moving(velocity_setup):
    """A state of coop_velocity's tree: the object turned about three axes, every joint moving."""
    system = velocity_setup.system.tree
    rng = np.random.default_rng(47)
    pose = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.4, -0.3, 0.2]))
    thetas = [rng.uniform(-1.0, 1.0, branch.n) for branch in system.branches]
    rates = [rng.uniform(-0.3, 0.3, branch.n) for branch in system.branches]
    state = system.state(pose, thetas, rates)
    v = state.v.copy()
    v[:6] += rng.uniform(-0.05, 0.05, 6)  # some momentum: the object moves on its own too
    return system.state_from_qv(state.q, v)


@pytest.mark.parametrize("share", [None, [0.2, 0.3, 0.25, 0.4, 0.1, 0.33]])
def test_the_share_pass_is_the_python_reference(velocity_setup, moving, share):
    """Jʰ (46) and its parts, H*ʰ and the share model (47), scalar and non-scalar A_h."""
    system = moving.system
    law = velocity_setup.controllers[0].law.law
    for h in range(system.count):
        robot = DistributedLaw(system, h, law, share=share)
        measurement = measure(moving, h)
        gjm, inertia = robot.compiled.distributed(measurement)
        expected = distributed_gjm(
            system, h, measurement.object_pose, measurement.theta, robot.share
        )
        for name in ("gjm", "full", "H_tilde", "H_hm"):
            close(getattr(gjm, name), getattr(expected, name))
        close(gjm.determinant, expected.determinant)
        close(gjm.smallest_singular_value, expected.smallest_singular_value)
        assert gjm.index == expected.index == h
        close(inertia, robot.reduced_inertia(measurement))
        compiled = robot.compiled.share_model(measurement)
        for ours, theirs in zip(compiled, share_model(robot, measurement), strict=True):
            close(ours, theirs)


def test_a_share_pass_pickles(velocity_setup, moving):
    law = velocity_setup.controllers[1].law
    copy = pickle.loads(pickle.dumps(law.compiled))
    assert isinstance(copy, SharePass) and copy.index == 1
    measurement = measure(moving, 1)
    close(copy.share_model(measurement).inertia, law.compiled.share_model(measurement).inertia)


@pytest.mark.parametrize("wrench", [np.zeros(6), WRENCH], ids=["free", "wrench"])
def test_the_compiled_servo_loop_is_the_python_one(moving, wrench):
    """Momentum, velocity and five RKMK4 steps of 2 ms under held rates."""
    model = moving.system.model
    ours, theirs = coop_servo_loop(model), PythonCoopServoRK4(model)
    q, v = moving.q, moving.v
    close(ours.momentum(q, v), theirs.momentum(q, v))
    rates = 1.3 * v[6:]
    momentum = theirs.momentum(q, v)
    close(ours.velocity(q, rates, momentum), theirs.velocity(q, rates, momentum))
    for actual, expected in zip(
        ours.advance(q, v, rates, wrench, 0.002, 5),
        theirs.advance(q, v, rates, wrench, 0.002, 5),
        strict=True,
    ):
        close(actual, expected)


def test_the_servo_loops_kept_mass_matrix_changes_nothing(moving):
    """Chained T1 steps reuse the CRBA at the configuration they start from: bit for bit the
    same as a fresh loop (which has nothing to reuse) at every step."""
    model = moving.system.model
    chained = coop_servo_loop(model)
    q, v = moving.q, moving.v
    rng = np.random.default_rng(8)
    for _ in range(10):
        rates = v[6:] + rng.normal(scale=0.05, size=v.size - 6)  # a new command each T1
        fresh = coop_servo_loop(model).advance(q, v, rates, WRENCH, 0.001, 1)
        q, v = chained.advance(q, v, rates, WRENCH, 0.001, 1)
        np.testing.assert_array_equal(q, fresh[0])
        np.testing.assert_array_equal(v, fresh[1])


def test_the_compiled_servo_period_is_the_python_rounds():
    """Three periods of coop_velocity (with an object wrench) by both routes, same states."""
    setups = [build(load_scenario("coop_velocity")) for _ in range(2)]
    for setup in setups:
        setup.plant.object_wrench = WRENCH
    fused = compiled_servo_period(setups[0])
    assert isinstance(fused, CompiledServoPeriod)
    states = [setup.initial for setup in setups]
    for k in range(3):
        target = setups[0].trajectory.target(k * setups[0].period)
        measured = []
        for setup, state in zip(setups, states, strict=True):
            measurements = setup.system.measurements(setup.system.measure(state))
            for controller, measurement in zip(setup.controllers, measurements, strict=True):
                controller.command(measurement, target)
            measured.append(measurements)
        ours = fused(states[0])
        digital = IDEAL.start(setups[1].period, setups[1].rate_period)
        theirs = _servo_period(setups[1], states[1], measured[1], digital, {})
        close(ours[0].q, theirs[0].q)
        close(ours[0].v, theirs[0].v)
        close(ours[1], theirs[1])  # the first T1 rate commands
        close(ours[2], theirs[2])  # the estimates right after their update at kT
        for mine, python in zip(setups[0].controllers, setups[1].controllers, strict=True):
            close(mine.estimate, python.estimate)
            for a, b in zip(mine.estimator.last, python.estimator.last, strict=True):
                close(a, b)
        states = [ours[0], PlantState(*theirs[0])]
    assert np.abs(states[0].v[:6]).max() > 0.0 and np.abs(ours[2]).max() > 0.0


def test_the_compiled_period_is_only_for_cooperative_servos(velocity_setup):
    tracking = build(load_scenario("coop_tracking"))
    assert "not the CoopVelocityServoPlant" in compiled_servo_period(tracking).reason
    single = build(load_scenario("planar_tracking_velocity"))
    assert "not the CoopVelocityServoPlant" in compiled_servo_period(single).reason


def test_the_robot_views_are_the_python_ones(moving):
    """Each robot's q, v (exact: the same Pinocchio kinematics) and momentum, also unpickled."""
    system = moving.system
    qs, vs = single_robot_states(moving)
    momenta = robot_momenta(system, qs, vs)
    views = RobotViews(system, system)
    for found in (views.at(moving), pickle.loads(pickle.dumps(views)).at(moving)):
        for ours, theirs in zip(found.qs + found.vs, qs + vs, strict=True):
            close(ours, theirs)
        close(found.momenta, momenta)
    assert np.abs(momenta).max() > 1e3  # the robots move: the momenta are not zero
