"""Compliant contact between robot A's hand and the 300 kg box, on the scene's plant.

The hand is ``sixdof_hand``: robot A with a 5 cm collision sphere on its end effector.

* The geometry: coal's depth, normal and point against the sphere-on-a-face closed form.
* The plant's second free flyer: the box, out of reach, tumbles as the closed form says
  inside the scene (the brackets of both free flyers, gjmctl.integrator.algebra_rate).
* The stiff limit: a strike at k = 1e6 N/m meets the impulsive map (Routh's method,
  Stronge's e) within 5 % in impulse, in the base's twist jump and in the joint-rate jump
  (measured 0.05–1.5 %, 0.2–2.2 %, 0.2–0.7 %); damped, with e = exp(−πζ/√(1 − ζ²)) of the
  spring–damper's damping ratio ζ = c / (2√(k m)), m = 1/(nᵀGn).
* Conservation: momentum through every strike to 1e-12 relative; without damping and
  friction the kinetic energy after separation is the energy before to 1e-8.
* The Tohoku preset: the normal force never pulls, the friction stays within μ f_n.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.capture import CaptureScene, axisymmetric_attitude, impulsive_impact
from gjmctl.capture.contact import TOHOKU, CompliantContact, ContactLaw
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.exceptions import ModelError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from tests.test_capture_impact import ROBOT, SCENE, momentum_change

#: Robot A with a hand: the same robot, and a 5 cm collision sphere on its end effector.
HAND = CaptureScene(gjmctl.load_robot("sixdof_hand"), SCENE.target)
#: The hand's sphere [m], as sixdof_hand.urdf has it.
RADIUS = 0.05
#: Robot A's start: zero momentum, the joints turning.
ROBOT_STATE = ROBOT.state(
    theta=[0.1, 0.5, -0.3, 0.2, 0.4, 0.1], theta_dot=[0.05, 0.1, -0.05, 0.02, 0.03, 0.01]
)
SPIN = np.deg2rad(10.0) * np.ones(3) / np.sqrt(3.0)


def hand_centre() -> np.ndarray:
    pin.forwardKinematics(ROBOT.model, ROBOT.data, ROBOT_STATE.q)
    return pin.updateFramePlacement(ROBOT.model, ROBOT.data, ROBOT.frame_id).translation.copy()


def touching(gap: float = 0.0) -> PlantState:
    """The box's top face ``gap`` [m] below the hand's sphere, rising at 5 cm/s."""
    up = np.array([0.0, 0.0, 1.0])
    box = SCENE.target.state(Pose(p=hand_centre() - (0.75 + RADIUS + gap) * up), 0.05 * up, SPIN)
    return HAND.state(PlantState(np.asarray(ROBOT_STATE.q), np.asarray(ROBOT_STATE.v)), box)


def strike(law: ContactLaw, state: PlantState, limit: int = 400, timed: bool = False):
    """Run 1 ms intervals, joint torques zero, until the contact has ended: the state after,
    the impulse on the hand, the peak force (and with ``timed`` how long it touched [s])."""
    plant = CompliantScenePlant(CompliantContact(HAND, law))
    impulse, peak, touched = np.zeros(3), 0.0, 0
    for k in range(limit):
        out = plant.strike(state, np.zeros(6), 1e-3)
        state, impulse, peak = out.state, impulse + out.impulse, max(peak, out.peak_force)
        touched += bool(out.impulse.any())
        if k > 0 and not out.impulse.any():
            return (state, impulse, peak, touched * 1e-3) if timed else (state, impulse, peak)
    raise AssertionError("the contact did not end")


def test_the_contact_geometry_is_the_sphere_on_a_face() -> None:
    state = touching(gap=-0.004)  # 4 mm into the top face
    contact = CompliantContact(HAND, TOHOKU).at(state.q, state.v)
    assert contact.depth == pytest.approx(0.004, abs=1e-12)
    np.testing.assert_allclose(contact.normal, [0.0, 0.0, 1.0], atol=1e-12)
    # the midpoint of the sphere's deepest point and the face's nearest point
    expected = hand_centre() - np.array([0.0, 0.0, RADIUS - 0.002])
    np.testing.assert_allclose(contact.point, expected, atol=1e-12)
    apart = touching(gap=0.01)
    assert not CompliantContact(HAND, TOHOKU).at(apart.q, apart.v).force.any()


def test_the_box_out_of_reach_tumbles_as_the_closed_form_inside_the_scene() -> None:
    state = touching(gap=1.0)
    plant = CompliantScenePlant(CompliantContact(HAND, TOHOKU), max_step=0.01)
    for _ in range(50):  # 5 s
        state = plant.advance(state, np.zeros(6), 0.1)
    _, box = HAND.split(state)
    exact, _ = axisymmetric_attitude(SCENE.target.inertia, np.eye(3), SPIN, 5.0)
    ours = pin.Quaternion(box.q[6], *box.q[3:6]).toRotationMatrix()
    assert np.linalg.norm(pin.log3(exact.T @ ours)) < 1e-11
    assert momentum_change(touching(gap=1.0), state, HAND) < 1e-12


@pytest.mark.parametrize(
    ("damping", "friction"), [(0.0, 0.0), (0.0, 0.3), (0.0, 1.0), (200.0, 0.0)]
)
def test_a_stiff_strike_meets_the_impulsive_map(damping, friction) -> None:
    stiffness = 1e6
    before = touching()
    after, impulse, _ = strike(ContactLaw(stiffness, damping, friction), before)
    hand = hand_centre() - np.array([0.0, 0.0, RADIUS])
    normal = np.array([0.0, 0.0, 1.0])
    jacobian = HAND.point_jacobian(before.q, hand)
    inverse = inverse_mass_matrix(HAND.model, HAND.model.createData(), before.q)
    mass = 1.0 / float(normal @ jacobian @ inverse @ jacobian.T @ normal)  # what the hand meets
    ratio = damping / (2.0 * np.sqrt(stiffness * mass))
    restitution = float(np.exp(-np.pi * ratio / np.sqrt(1.0 - ratio**2)))
    rigid = impulsive_impact(HAND, before, hand, normal, restitution, friction)
    assert np.linalg.norm(impulse - rigid.impulse) < 0.05 * np.linalg.norm(rigid.impulse)
    ours, theirs = after.v - before.v, rigid.after.v - before.v
    for block in (slice(0, 6), slice(6, 12)):  # the base's twist, the joint rates
        assert np.linalg.norm(ours[block] - theirs[block]) < 0.05 * np.linalg.norm(theirs[block])
    assert momentum_change(before, after, HAND) < 1e-12
    if damping == 0.0 and friction == 0.0:
        energy = HAND.kinetic_energy(before)
        assert HAND.kinetic_energy(after) == pytest.approx(energy, rel=1e-8)


def test_the_tohoku_contact_pushes_never_pulls_and_keeps_to_the_cone() -> None:
    contact = CompliantContact(HAND, TOHOKU)
    plant = CompliantScenePlant(contact)
    state, forces = touching(), []
    for _ in range(300):
        state = plant.advance(state, np.zeros(6), 1e-3)
        forces.append(contact.at(state.q, state.v))
    touched = [f for f in forces if f.depth > 0.0]
    assert touched and touched[-1] is not forces[-1]  # it touched, and let go
    for f in touched:
        pushing = float(f.normal @ f.force)
        assert pushing >= 0.0
        assert np.linalg.norm(f.force - pushing * f.normal) <= TOHOKU.friction * pushing * (
            1 + 1e-12
        )
    assert momentum_change(touching(), state, HAND) < 1e-12


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ((0.0, 20.0, 0.3), "contact stiffness must be finite and positive"),
        ((1e3, -1.0, 0.3), "contact damping must be finite and nonnegative"),
        ((1e3, 20.0, float("nan")), "contact friction must be finite and nonnegative"),
    ],
)
def test_a_bad_contact_law_is_refused(arguments, message) -> None:
    with pytest.raises(ModelError, match=message):
        ContactLaw(*arguments)
    with pytest.raises(ModelError, match="the hand's radius must be positive"):
        CompliantContact(SCENE, TOHOKU, hand_radius=0.0)
    with pytest.raises(ModelError, match="has 0 collision shapes on its hand 'end_effector'"):
        CompliantContact(SCENE, TOHOKU)  # robot A's own URDF has none


def test_the_urdf_hand_is_the_sphere_of_its_radius() -> None:
    state = touching(gap=-0.003)
    from_urdf = CompliantContact(HAND, TOHOKU).at(state.q, state.v)
    given = CompliantContact(SCENE, TOHOKU, hand_radius=RADIUS).at(state.q, state.v)
    for ours, theirs in zip(from_urdf, given, strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=1e-12)


def _fingertips(first: bool = True, second: bool = True) -> CaptureScene:
    """sixdof_hand with its fingertip sphere, one 8 cm beside it (hand frame y), or both."""
    robot = gjmctl.load_robot("sixdof_hand")
    urdf = robot.urdf_xml
    if not first:
        opening = urdf.rindex("<collision>")
        urdf = urdf[:opening] + urdf[urdf.index("</collision>", opening) + len("</collision>") :]
    if second:
        urdf = urdf[: urdf.rindex("</link>")] + (
            '<collision>\n      <origin xyz="0 0.08 0" rpy="0 0 0"/>\n'
            '      <geometry><sphere radius="0.05"/></geometry>\n    </collision>\n'
            "  </link>\n</robot>"
        )
    twin = gjmctl.Robot(urdf, robot.frame_name, robot.task, "fingertips", robot.source)
    return CaptureScene(twin, SCENE.target)


def test_a_hand_of_several_shapes_takes_the_sum_of_their_contacts() -> None:
    """Each shape's contact is one sphere's; the hand takes their sum, and the nearest reports."""
    scene = _fingertips()
    both = CompliantContact(scene, TOHOKU)
    assert len(both.hand_shapes) == 2
    parts = [CompliantContact(_fingertips(second=False), TOHOKU)]
    parts.append(CompliantContact(_fingertips(first=False), TOHOKU))
    robot_state, _ = HAND.split(touching(gap=-0.004))
    hand = scene.robot.state_from_qv(robot_state.q, robot_state.v).frame_pose
    first, second = hand.position, hand.position + hand.rotation @ np.array([0.0, 0.08, 0.0])
    # the box's top face tilted so that it lies 2 mm nearer the second sphere's centre than
    # the first's: the first sinks 4 mm into it, the second 6 mm
    offset = second - first  # = a z + b e, e horizontal
    up = np.array([0.0, 0.0, 1.0])
    across = (offset - offset[2] * up) / np.linalg.norm(offset - offset[2] * up)
    aligned = np.arctan2(offset @ across, offset[2])
    turns = aligned + np.array([1.0, -1.0]) * np.arccos(-0.002 / np.linalg.norm(offset))
    turn = turns[np.argmin(np.abs(turns))]  # n = cos φ z + sin φ e with n · offset = −2 mm
    normal = np.cos(turn) * up + np.sin(turn) * across
    tilt = pin.exp3(turn * np.cross(up, across))  # turns z onto n
    centre = first - (RADIUS - 0.004) * normal - 0.75 * normal
    box = scene.target.state(Pose(tilt, centre), 0.05 * normal, SPIN)
    state = scene.state(robot_state, box)
    force, on_hand = both.joint_force(state.q, state.v)
    contact = both.at(state.q, state.v)
    pushed = [part.joint_force(state.q, state.v) for part in parts]
    alone = [part.at(state.q, state.v) for part in parts]
    np.testing.assert_allclose(force, pushed[0][0] + pushed[1][0], rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(on_hand, pushed[0][1] + pushed[1][1], atol=1e-12)
    np.testing.assert_allclose(contact.force, on_hand, atol=1e-12)
    depths = [c.depth for c in alone]
    assert min(depths) > 0.0 and abs(depths[0] - depths[1]) > 1e-3  # both touch, unequally
    deeper = alone[int(np.argmax(depths))]
    assert contact.depth == deeper.depth and np.array_equal(contact.point, deeper.point)
    # a strike on both spheres keeps the scene's momentum, like one sphere's
    plant = CompliantScenePlant(both)
    after = plant.strike(state, np.zeros(6), 0.05)
    assert after.impulse.any()
    start, end = scene.momentum(state), scene.momentum(after.state)
    size = max(np.abs(start.linear).max(), np.abs(start.angular).max())
    assert np.abs(
        np.concatenate([end.linear - start.linear, end.angular - start.angular])
    ).max() < (1e-9 * size)
