"""The plants' Lie-group RK4 (gjmctl.integrator) converges at fourth order in all of q.

Set-up: robot A (``sixdof``) from a random pose with joint rates and an extra
base twist whose angular part is not along one axis, so the base rotates in
3-D and its angular velocity changes direction (the velocities of SE(3) do
not commute along the path: the case where a scheme that ignores the Lie
bracket drops to second order). Constant joint torques over T = 1 s.

Measure: at the end, the base position, base orientation and joint-angle
errors (``pin.difference`` against a reference at 1/4096 s, its own error
~1e-16 relative by the order found) at steps 1/32 … 1/256 s, where the
errors (1e-9 … 1e-13) are far above rounding (~1e-15 here) and far below
1. The observed order log2(e(h)/e(h/2)) must exceed 3.5 for each part, for
the compiled loop and the Python step alike.

The velocity-servo plants (first order: q̇ = q·v(q, θ̇) with the joints given
exactly) are measured the same way at 1/8 … 1/64 s, on the base (or, for the
cooperative tree, the object) pose, the joints being exact there.

Contrast (the test can fail): classical RK4 applied through ``pin.integrate``
without the bracket terms — the scheme the plants used before — shows order
2.0 in the base pose and 4.0 in the joints on the same problem.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.coop.plant import CoopVelocityServoPlant
from gjmctl.integrator import algebra_rate, lie_rk4_step
from gjmctl.native import model_arrays
from gjmctl.plant import PlantState
from gjmctl.servo_plant import PythonServoRK4, VelocityServoPlant
from tests.conftest import robot_named

DURATION = 1.0  # [s]
STEPS = (32, 64, 128, 256)  # steps per second
REFERENCE_STEPS = 4096
MIN_ORDER = 3.5
#: The velocity-servo plants integrate only q̇ = q·v(q): errors are smaller, steps coarser.
SERVO_STEPS = (8, 16, 32, 64)
#: Error columns of the base (or object) pose: position, orientation.
BASE = slice(0, 2)


@pytest.fixture(scope="module")
def problem():
    """Robot A, a start with 3-D base rotation, held torques and its ABA."""
    robot = robot_named("sixdof")
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(1)
    start = robot.state(rng.uniform(-1.0, 1.0, 6), 0.5 * rng.uniform(-1.0, 1.0, 6))
    v = np.array(start.v)
    v[:6] += rng.uniform(-0.3, 0.3, 6)  # a base twist of its own, angular part off-axis
    force = np.concatenate((np.zeros(6), rng.uniform(-2.0, 2.0, 6)))

    def acceleration(q, v):
        return pin.aba(model, data, q, v, force, pin.Convention.WORLD)

    return robot, np.array(start.q), v, force, acceleration


def _errors(model, q, reference) -> np.ndarray:
    """[base position, base orientation, joints] error norms of q against the reference."""
    difference = pin.difference(model, reference, q)
    return np.array([np.linalg.norm(d) for d in (difference[:3], difference[3:6], difference[6:])])


def _orders(final, model, reference, steps=STEPS, parts=slice(0, 3)) -> np.ndarray:
    """Observed orders between successive steps, shape (len(steps) - 1, 3).

    ``parts``: the error columns that must be far above rounding (1e-14) and
    below 1e-3 (those the caller asserts an order for).
    """
    errors = np.array([_errors(model, final(k), reference) for k in steps])
    checked = errors[:, parts]
    assert (checked > 1e-14).all() and (checked < 1e-3).all(), errors
    return np.log2(errors[:-1] / errors[1:])


def _python(problem, per_second: int, step_function=None) -> np.ndarray:
    robot, q, v, _, acceleration = problem
    step = 1.0 / per_second

    def field(q, v):
        return v, acceleration(q, v)

    for _ in range(round(DURATION * per_second)):
        if step_function is None:
            q, v = lie_rk4_step(robot.model, q, v, step, field)
        else:
            q, v = step_function(robot.model, q, v, step, acceleration)
    return q


def _classical(model, q, v, step, acceleration):
    """Classical RK4 through pin.integrate, no bracket terms: the old plants' scheme."""
    a1 = acceleration(q, v)
    v2 = v + 0.5 * step * a1
    a2 = acceleration(pin.integrate(model, q, 0.5 * step * v), v2)
    v3 = v + 0.5 * step * a2
    a3 = acceleration(pin.integrate(model, q, 0.5 * step * v2), v3)
    v4 = v + step * a3
    a4 = acceleration(pin.integrate(model, q, step * v3), v4)
    q_next = pin.integrate(model, q, step / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4))
    return q_next, v + step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


def _hat(twist: np.ndarray) -> np.ndarray:
    """The 4×4 form [[ω̂, v], [0, 0]] of a twist [v; ω]."""
    matrix = np.zeros((4, 4))
    matrix[:3, :3] = pin.skew(twist[3:])
    matrix[:3, 3] = twist[:3]
    return matrix


def test_the_bracket_is_the_commutator_of_se3():
    """algebra_rate's brackets (pin.Motion.cross) against AB − BA of the 4×4 forms."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        theta, xi = rng.normal(size=(2, 6))
        a, b = _hat(theta), _hat(xi)
        once = a @ b - b @ a
        twice = a @ once - once @ a
        expected = b + 0.5 * once + twice / 12.0
        rate = _hat(algebra_rate(np.concatenate((theta, [0.7])), np.concatenate((xi, [0.3])))[:6])
        np.testing.assert_allclose(rate, expected, rtol=0, atol=1e-14)
        assert algebra_rate(np.concatenate((theta, [0.7])), np.concatenate((xi, [0.3])))[6] == 0.3


def test_python_step_is_fourth_order_in_base_and_joints(problem):
    robot = problem[0]
    reference = _python(problem, REFERENCE_STEPS)
    orders = _orders(lambda k: _python(problem, k), robot.model, reference)
    assert (orders > MIN_ORDER).all(), orders


def test_compiled_loop_is_fourth_order_and_is_the_python_step(problem):
    loop = pytest.importorskip("gjmctl._native")
    robot, q, v, force, _ = problem
    compiled = loop.HeldTorqueRK4(model_arrays(robot.model))

    def final(per_second: int) -> np.ndarray:
        steps = round(DURATION * per_second)
        return compiled.advance(q, v, force[6:], 1.0 / per_second, steps)[0]

    reference = final(REFERENCE_STEPS)
    orders = _orders(final, robot.model, reference)
    assert (orders > MIN_ORDER).all(), orders
    # The same stages as the Python step: equal to rounding (1e-12 of the state).
    np.testing.assert_allclose(final(64), _python(problem, 64), rtol=0, atol=1e-12)


@pytest.mark.parametrize("time_constant", [0.0, 0.05])
def test_compiled_servo_loop_is_the_python_one(problem, time_constant):
    """ServoRK4 against PythonServoRK4: the same stages (rounding: 1e-12 of the state)."""
    native = pytest.importorskip("gjmctl._native")
    robot, q, v, _, _ = problem
    compiled = native.ServoRK4(model_arrays(robot.model))
    python = PythonServoRK4(robot.model)
    command = np.array([0.4, -0.3, 0.5, 0.2, -0.6, 0.3])
    ours = compiled.advance(q, v[6:], command, time_constant, 0.001, 10)
    theirs = python.advance(q, v[6:], command, time_constant, 0.001, 10)
    np.testing.assert_allclose(ours[0], theirs.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours[1], theirs.v, rtol=0, atol=1e-12)
    assert np.abs(ours[0] - q).max() > 1e-4  # it moved


def test_without_the_bracket_the_base_is_second_order(problem):
    """The contrast of the module doc: the old scheme, on the same problem and reference."""
    robot = problem[0]
    reference = _python(problem, REFERENCE_STEPS)
    orders = _orders(lambda k: _python(problem, k, _classical), robot.model, reference)
    assert (np.abs(orders[:, :2] - 2.0) < 0.2).all(), orders  # base position, orientation
    assert (orders[:, 2] > MIN_ORDER).all(), orders  # joints


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_velocity_servo_plant_is_fourth_order(problem, loop):
    """q̇ = q·v(q, θ̇) with the zero-momentum base twist, rates varying in time (first order)."""
    robot, q, v, _, _ = problem
    plant = VelocityServoPlant(robot, time_constant=0.3, adaptive=False)  # the fixed steps' order
    if loop == "python":
        plant.loop = PythonServoRK4(robot.model)
    else:
        pytest.importorskip("gjmctl._native")
    rate = np.array([0.4, -0.3, 0.5, 0.2, -0.6, 0.3])

    def final(per_second: int) -> np.ndarray:
        plant.max_step = 1.0 / per_second
        return plant.advance(PlantState(q, v), rate, DURATION).q

    reference = final(REFERENCE_STEPS)
    orders = _orders(final, robot.model, reference, SERVO_STEPS, BASE)
    assert (orders[:, BASE] > MIN_ORDER).all(), orders  # the base: the joints are exact here


def test_cooperative_velocity_servo_plant_is_fourth_order():
    """The object is the free-flyer root; an external wrench changes the momentum as well."""
    from gjmctl.sim.build import build
    from gjmctl.sim.spec import load_scenario

    setup = build(load_scenario("coop_velocity"))
    system = setup.plant.system
    wrench = np.array([2.0, -1.0, 0.5, 0.3, 0.2, -0.4])
    plant = CoopVelocityServoPlant(system, object_wrench=wrench, adaptive=False)
    rates = 0.3 * np.sin(np.arange(system.n) + 1.0)  # every joint moving, tree order

    def final(per_second: int) -> np.ndarray:
        plant.max_step = 1.0 / per_second
        return plant.advance(setup.initial, rates, DURATION).q

    reference = final(REFERENCE_STEPS)
    orders = _orders(final, system.model, reference, SERVO_STEPS, BASE)
    assert (orders[:, BASE] > MIN_ORDER).all(), orders  # the object's pose
