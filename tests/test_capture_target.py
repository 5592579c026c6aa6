"""The free-floating target (gjmctl.capture.target), checked three independent ways.

* against the closed-form torque-free rotation of an axisymmetric body
  (:func:`axisymmetric_attitude`), to 1e-11 rad over 10 s (measured 8e-14; the bound is the
  default per-step tolerance 1e-13 times the ~1000 steps, with a margin of ten);
* by its convergence order at fixed steps: 4 (RKMK4), the error ratio for halved steps
  within 16 ± 2;
* against MuJoCo (its RK4 at 1e-4 s) on an asymmetric box, where no closed form exists: the
  attitude and angular momentum within 1e-8 over 10 s (measured 7e-12);
* by its conservation laws: momentum and energy of the intermediate-axis flip over 20 s.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gjmctl.capture import FreeTarget, axisymmetric_attitude
from gjmctl.exceptions import GjmctlError, ModelError, StateError
from gjmctl.pose import Pose

START = pin.rpy.rpyToMatrix(0.3, -0.2, 0.7)
#: The issue's robot-A target: a uniform 1.0 × 1.0 × 1.5 m, 300 kg box (axisymmetric about z).
BOX = FreeTarget("box", (1.0, 1.0, 1.5), 300.0)
#: An asymmetric box: its y axis is the intermediate one.
BRICK = FreeTarget("box", (0.4, 1.0, 1.6), 120.0)


def rotation(state) -> np.ndarray:
    """The body axes in the inertial frame, from the free flyer's quaternion."""
    return pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()


def angle_between(first: np.ndarray, second: np.ndarray) -> float:
    """The angle of the rotation from one attitude to the other [rad]."""
    return float(np.linalg.norm(pin.log3(first.T @ second)))


@pytest.mark.parametrize("target", [BOX, FreeTarget("cylinder", (0.5, 1.5), 300.0)])
def test_an_axisymmetric_target_turns_as_the_closed_form_says(target) -> None:
    spin = np.array([0.2, -0.1, 1.0])  # body frame [rad/s]: coning and spinning
    start = target.state(Pose(START, np.array([1.0, 2.0, 3.0])), [0.1, 0.0, -0.2], START @ spin)
    for time in (1.0, 10.0):
        end = target.fly(start, time)
        exact, exact_spin = axisymmetric_attitude(target.inertia, START, spin, time)
        assert angle_between(exact, rotation(end)) < 1e-11
        np.testing.assert_allclose(end.v[3:], exact_spin, rtol=0.0, atol=1e-12)
        # the centre of mass flies straight on
        straight = np.array([1.0, 2.0, 3.0]) + time * np.array([0.1, 0.0, -0.2])
        np.testing.assert_allclose(end.q[:3], straight, rtol=0.0, atol=1e-11)


def test_fixed_steps_converge_at_order_four() -> None:
    spin = np.array([0.5, 0.0, 2.0])
    start = BOX.state(Pose(START), spin=START @ spin)
    exact, _ = axisymmetric_attitude(BOX.inertia, START, spin, 10.0)
    errors = [
        angle_between(exact, rotation(BOX.fly(start, 10.0, max_step=h, adaptive=False)))
        for h in (0.05, 0.025, 0.0125)
    ]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(np.abs(ratios - 16.0) < 2.0), errors


def test_the_intermediate_axis_flips_and_momentum_and_energy_stay() -> None:
    spin = np.array([1e-3, 1.0, 1e-3])  # about the intermediate axis, slightly off
    start = BRICK.state(Pose(START), spin=START @ spin)
    momentum, energy = BRICK.momentum(start), BRICK.kinetic_energy(start)
    axis_y = []
    state = start
    for _ in range(200):  # 20 s in 0.1 s legs
        state = BRICK.fly(state, 0.1)
        axis_y.append(state.v[4])
        np.testing.assert_allclose(BRICK.momentum(state).angular, momentum.angular, atol=1e-11)
        np.testing.assert_allclose(BRICK.momentum(state).linear, momentum.linear, atol=1e-12)
        assert BRICK.kinetic_energy(state) == pytest.approx(energy, rel=1e-12)
    assert min(axis_y) < -0.9  # the body turned over: ω_y went from +1 to nearly −1 rad/s


def test_an_asymmetric_target_agrees_with_mujoco() -> None:
    import mujoco  # the test extra's

    inertia = np.diag(BRICK.inertia)
    moments = " ".join(repr(float(i)) for i in inertia)
    xml = (
        '<mujoco><option gravity="0 0 0" timestep="1e-4" integrator="RK4"/><worldbody>'
        f'<body><freejoint/><inertial pos="0 0 0" mass="{BRICK.mass}" '
        f'diaginertia="{moments}"/></body>'
        "</worldbody></mujoco>"
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    spin = np.deg2rad(10.0) * np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)  # inertial [rad/s]
    start = BRICK.state(Pose(START), [0.1, 0.0, 0.0], spin)
    quaternion = pin.Quaternion(START)
    data.qpos[3:] = [quaternion.w, quaternion.x, quaternion.y, quaternion.z]
    data.qvel[:3], data.qvel[3:] = [0.1, 0.0, 0.0], START.T @ spin  # MuJoCo: ω in the body
    for _ in range(100_000):
        mujoco.mj_step(model, data)
    ours = BRICK.fly(start, 10.0)
    theirs = pin.Quaternion(*data.qpos[3:]).toRotationMatrix()  # (w, x, y, z)
    assert angle_between(theirs, rotation(ours)) < 1e-8
    their_momentum = theirs @ (np.diag(inertia) @ data.qvel[3:])
    ours_momentum = BRICK.momentum(ours).angular
    assert np.linalg.norm(their_momentum - ours_momentum) < 1e-8 * np.linalg.norm(ours_momentum)
    np.testing.assert_allclose(data.qpos[:3], ours.q[:3], rtol=0.0, atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(
    size=st.tuples(*[st.floats(0.05, 3.0)] * 3),
    mass=st.floats(0.1, 5000.0),
    spin=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
)
def test_any_box_keeps_its_momentum_and_energy(size, mass, spin) -> None:
    target = FreeTarget("box", size, mass)
    moments = np.diag(target.inertia)
    assert np.all(moments > 0.0)
    assert np.all(2.0 * moments <= moments.sum() * (1.0 + 1e-12))  # the triangle inequality
    start = target.state(Pose(START), [0.3, -0.1, 0.2], spin)
    momentum = target.momentum(start)
    np.testing.assert_allclose(momentum.linear, mass * np.array([0.3, -0.1, 0.2]), rtol=1e-14)
    inertial = START @ target.inertia @ START.T
    np.testing.assert_allclose(momentum.angular, inertial @ np.array(spin), atol=1e-12 * mass)
    end = target.fly(start, 1.0)
    # relative, above what rounding in the straight flight alone gives (m × 1 m²/s × 1e-14)
    bound = 1e-10 * np.linalg.norm(momentum.angular) + 1e-14 * mass
    assert np.linalg.norm(target.momentum(end).angular - momentum.angular) <= bound
    energy = target.kinetic_energy(start)
    assert target.kinetic_energy(end) == pytest.approx(energy, rel=1e-10)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("sphere", (1.0,), 1.0), r"shape 'sphere' is not one of 'box', 'cylinder'"),
        (("box", (1.0, 2.0), 1.0), r"3 positive lengths \(x, y, z\)"),
        (("cylinder", (1.0, -2.0), 1.0), r"2 positive lengths \(radius, length\)"),
        (("box", (1.0, 1.0, float("nan")), 1.0), "positive lengths"),
        (("box", (1.0, 1.0, 1.0), 0.0), "mass is positive and finite"),
    ],
)
def test_a_bad_target_is_refused_with_what_is_valid(arguments, message) -> None:
    with pytest.raises(ModelError, match=message):
        FreeTarget(*arguments)


def test_a_bad_twist_and_an_asymmetric_closed_form_are_refused() -> None:
    with pytest.raises(StateError, match="target spin must be 3 finite numbers"):
        BOX.state(Pose(), spin=[0.0, float("inf"), 0.0])
    with pytest.raises(StateError, match="target velocity must be 3 finite numbers"):
        BOX.state(Pose(), velocity=[0.0, 1.0])
    with pytest.raises(GjmctlError, match="needs I_xx = I_yy"):
        axisymmetric_attitude(BRICK.inertia, START, np.ones(3), 1.0)
