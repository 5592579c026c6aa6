"""Robot A's hand strikes the 300 kg box: the scene and the impulsive impact map.

Checked against what does not share its code: Pinocchio's own ``impulseDynamics`` (a KKT
solve, not our Delassus one) for plastic sticking and for frictionless contact, to 1e-12 of
the velocities (1e-6 for sticking: Routh's integration is followed in 500 increments); the
scene's momentum, which an internal impulse cannot change, to 1e-12 relative; the energy
identities of a frictionless impact (none lost at e = 1, ½(1 − e²)(n·u⁻)²/(nᵀGn) lost
otherwise), to 1e-12 relative. Over random contacts (hypothesis): the impulse pushes
(Λ_n > 0) and stays in the friction cone, the points separate, and no impact makes energy.
The stiff limit of the compliant contact is tests/test_capture_contact.py's.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import gjmctl
from gjmctl.capture import FreeTarget
from gjmctl.capture.impact import impulsive_impact
from gjmctl.capture.scene import CaptureScene
from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.exceptions import StateError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

ROBOT = gjmctl.load_robot("sixdof")
SCENE = CaptureScene(ROBOT, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))


def struck(normal=(0.0, 0.0, 1.0), rates=(0.05, 0.1, -0.05, 0.02, 0.03, 0.01)):
    """The scene as the hand touches the box's face whose outward normal is ``normal``."""
    robot = ROBOT.state(theta=[0.1, 0.5, -0.3, 0.2, 0.4, 0.1], theta_dot=list(rates))
    pin.forwardKinematics(ROBOT.model, ROBOT.data, robot.q)
    hand = pin.updateFramePlacement(ROBOT.model, ROBOT.data, ROBOT.frame_id).translation.copy()
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    spin = np.deg2rad(10.0) * np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)  # 10°/s, oblique
    box = SCENE.target.state(Pose(p=hand - 0.75 * normal), velocity=0.05 * normal, spin=spin)
    return SCENE.state(PlantState(np.asarray(robot.q), np.asarray(robot.v)), box), hand, normal


def momentum_change(before, after, scene: CaptureScene = SCENE) -> float:
    """The largest change of the scene's momentum, relative to its size."""
    first, second = scene.momentum(before), scene.momentum(after)
    change = max(
        np.abs(second.linear - first.linear).max(), np.abs(second.angular - first.angular).max()
    )
    return change / max(np.abs(first.linear).max(), np.abs(first.angular).max())


def test_a_sticking_impact_is_pinocchios_and_keeps_the_momentum() -> None:
    state, hand, normal = struck()
    impact = impulsive_impact(SCENE, state, hand, normal, restitution=0.0, friction=10.0)
    assert not impact.sliding and impact.approach < 0.0
    theirs = pin.impulseDynamics(
        SCENE.model,
        SCENE.model.createData(),
        state.q,
        state.v,
        SCENE.point_jacobian(state.q, hand),
        0.0,
    )
    np.testing.assert_allclose(impact.after.v, theirs, rtol=0.0, atol=1e-6 * np.abs(state.v).max())
    relative = SCENE.point_jacobian(state.q, hand) @ impact.after.v
    assert np.abs(relative).max() < 1e-6 * -impact.approach  # the points move together
    assert momentum_change(state, impact.after) < 1e-12


@pytest.mark.parametrize("restitution", [0.0, 0.5, 1.0])
def test_a_frictionless_impact_is_pinocchios_and_loses_the_energy_theory_says(restitution) -> None:
    state, hand, normal = struck()
    impact = impulsive_impact(SCENE, state, hand, normal, restitution, friction=0.0)
    jacobian = SCENE.point_jacobian(state.q, hand)
    along = (normal @ jacobian)[None, :]
    theirs = pin.impulseDynamics(
        SCENE.model, SCENE.model.createData(), state.q, state.v, along, restitution
    )
    np.testing.assert_allclose(impact.after.v, theirs, rtol=0.0, atol=1e-12 * np.abs(state.v).max())
    inverse = inverse_mass_matrix(SCENE.model, SCENE.model.createData(), state.q)
    normal_inverse_mass = (along @ inverse @ along.T).item()  # nᵀ G n
    lost = 0.5 * (1.0 - restitution**2) * impact.approach**2 / normal_inverse_mass
    energy = SCENE.kinetic_energy(state)
    assert energy - SCENE.kinetic_energy(impact.after) == pytest.approx(lost, abs=1e-12 * energy)
    assert momentum_change(state, impact.after) < 1e-12


def test_where_newtons_restitution_would_make_energy_the_energetic_one_does_not() -> None:
    """Kane's paradox: e = 1 and μ = 1 on a slanted contact (the impact module's doc)."""
    state, hand, normal = struck(normal=(1.0, 1.0, 0.0), rates=(0.0,) * 6)
    jacobian = SCENE.point_jacobian(state.q, hand)
    inverse = inverse_mass_matrix(SCENE.model, SCENE.model.createData(), state.q)
    delassus, before = jacobian @ inverse @ jacobian.T, jacobian @ state.v
    newton = np.linalg.solve(delassus, -2.0 * float(normal @ before) * normal)  # u⁺ = u⁻ − 2u_n n
    tangential = newton - float(normal @ newton) * normal
    assert np.linalg.norm(tangential) <= float(normal @ newton)  # inside the cone: it sticks
    newton_after = state.v + inverse @ (jacobian.T @ newton)
    energy = SCENE.kinetic_energy(state)
    assert SCENE.kinetic_energy(PlantState(state.q, newton_after)) > 1.01 * energy  # +2.1 %
    ours = impulsive_impact(SCENE, state, hand, normal, restitution=1.0, friction=1.0)
    assert SCENE.kinetic_energy(ours.after) <= energy
    assert momentum_change(state, ours.after) < 1e-12


def test_points_that_do_not_approach_exchange_nothing() -> None:
    state, hand, normal = struck(normal=(0.0, 0.0, -1.0))  # the box recedes from the hand
    impact = impulsive_impact(SCENE, state, hand, normal)
    assert impact.approach >= 0.0
    assert np.all(impact.impulse == 0.0) and impact.after is state


@settings(max_examples=40, deadline=None)
@example(  # a slide 90 times faster than the approach, which it first speeds up (found here)
    normal=(-0.6875, 0.0, 0.25),
    rates=(0.0, 0.0625, 0.0, 0.125, 0.0, 0.0),
    restitution=0.0,
    friction=1.0,
)
@example(  # a stick whose rounding left a 1e-17 m/s "slide" off the plane (it made 0.5 % energy)
    normal=(-0.4554, -0.0645, -0.0102),
    rates=(-0.0497, -0.187, 0.2621, 0.2496, -0.0412, -0.0898),
    restitution=1.0,
    friction=1.2511,
)
@example(  # e so small that the restitution ends inside the step that crosses n·u = 0
    normal=(0.0, 1.0, 0.0), rates=(0.0,) * 6, restitution=0.001953125, friction=1.0
)
@given(
    normal=st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda n: np.linalg.norm(n) > 0.1),
    rates=st.tuples(*[st.floats(-0.3, 0.3)] * 6),
    restitution=st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0)),
    friction=st.one_of(st.just(0.0), st.floats(0.0, 1.5)),
)
def test_any_impact_pushes_keeps_to_the_cone_separates_and_makes_no_energy(
    normal, rates, restitution, friction
) -> None:
    state, hand, normal = struck(normal, rates)
    impact = impulsive_impact(SCENE, state, hand, normal, restitution, friction)
    jacobian = SCENE.point_jacobian(state.q, hand)
    if impact.approach >= 0.0:
        assert impact.after is state
        return
    after = float(normal @ jacobian @ impact.after.v)
    assert after >= -1e-6 * -impact.approach  # they separate, or (e = 0) move on together
    if friction == 0.0:  # then e is also Newton's
        assert after == pytest.approx(-restitution * impact.approach, abs=1e-12)
    pushing = float(normal @ impact.impulse)
    assert pushing > 0.0
    tangential = np.linalg.norm(impact.impulse - pushing * normal)
    assert tangential <= friction * pushing + 1e-12 * np.linalg.norm(impact.impulse)
    energy = SCENE.kinetic_energy(state)
    assert SCENE.kinetic_energy(impact.after) <= energy * (1.0 + 1e-12)
    assert momentum_change(state, impact.after) < 1e-12


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"normal": [0.0, 0.0, 0.0]}, "finite nonzero 3-vector"),
        ({"restitution": 1.5}, r"restitution e lies in \[0, 1\]"),
        ({"friction": -0.1}, "friction mu is nonnegative"),
    ],
)
def test_a_bad_contact_is_refused(arguments, message) -> None:
    state, hand, normal = struck()
    with pytest.raises(StateError, match=message):
        impulsive_impact(SCENE, state, hand, **{"normal": normal, **arguments})


def test_a_part_of_the_wrong_size_is_refused() -> None:
    state, _, _ = struck()
    robot, target = SCENE.split(state)
    with pytest.raises(StateError, match="the target's state needs q of 7 and v of 6 numbers"):
        SCENE.state(robot, PlantState(target.q[:6], target.v))
    np.testing.assert_array_equal(SCENE.state(robot, target).q, state.q)
