"""The compiled compliant plant (``gjmctl._native.ContactRK4``) against the Python one.

The compiled loop runs the Python plant's stages and contact in C++ (native/contact_rk4.cpp).
Checked: the field (the scene's acceleration and the force on the hand) at generated states
of the cage's ten boxes, of a fingertip sphere and of a cylinder target, to 1e-12 of its
size (the same Pinocchio and coal calls, summed in another order); a whole interval through
contact (the same steps accepted, the state to 1e-12); every bundled capture run on it
reproducing its pinned record (``tests/test_records_before.py``); and the Python plant where
the module is missing or a shape is one the loop does not know.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gjmctl
import gjmctl.capture.plant
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.contact import TOHOKU, CompliantContact, ContactLaw
from gjmctl.capture.plant import CompliantScenePlant, _shape_spec
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

pytestmark = pytest.mark.skipif(
    gjmctl.capture.plant.compiled is None, reason="gjmctl._native is not built"
)

DUAL = gjmctl.load_robot("dualarm")
THETA = np.array(
    [0.4795, -1.1428, 2.0321, 0.0, -0.8893, -2.0503, -0.4795, -1.1428, 2.0321, 0.0, -0.8893, 2.0503]
)
CUP = DUAL.state(theta=THETA)
CAGE = CompliantContact(
    CaptureScene(DUAL, FreeTarget("box", (0.16, 0.16, 0.32), 4.096)),
    TOHOKU,
    hands=("left_hand", "right_hand"),
)
HAND = gjmctl.load_robot("sixdof_hand")
HAND_THETA = np.array([0.1, 0.5, -0.3, 0.2, 0.4, 0.1])
FINGERTIP = CompliantContact(
    CaptureScene(HAND, FreeTarget("cylinder", (0.5, 1.5), 300.0)), ContactLaw(1e5, 50.0, 0.3)
)

vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


def _state(contact: CompliantContact, robot_state, where, turn, twist, rates) -> PlantState:
    """The target ``where`` from the hand, turned by ``turn``, with the robot's joints at
    ``rates`` [rad/s]: a state near or in contact."""
    scene, hand = contact.scene, robot_state.frame_pose
    placement = Pose(pin.exp3(np.pi * turn), hand.position + hand.rotation @ where)
    target = scene.target.state(placement, twist[:3], twist[3:])
    v = np.zeros(scene.robot.model.nv)
    v[6:] = rates
    return scene.state(PlantState(robot_state.q, v), target)


def _python_field(contact: CompliantContact, state: PlantState, torque: np.ndarray):
    scene = contact.scene
    pushed, force = contact.joint_force(state.q, state.v)
    held = np.zeros(scene.model.nv)
    held[6 : scene.robot.model.nv] = torque
    data = scene.model.createData()
    return pin.aba(scene.model, data, state.q, state.v, held + pushed), force


def _agree(contact: CompliantContact, state: PlantState, torque: np.ndarray) -> None:
    plant = CompliantScenePlant(contact)
    acceleration, force = plant.compiled.field(state.q, state.v, torque)
    ours, theirs = _python_field(contact, state, torque)
    np.testing.assert_allclose(acceleration, ours, rtol=0.0, atol=1e-12 * max(1.0, abs(ours).max()))
    np.testing.assert_allclose(force, theirs, rtol=0.0, atol=1e-12 * max(1.0, abs(theirs).max()))


@settings(max_examples=120, deadline=None)
@given(
    where=vectors.map(lambda w: np.array([0.0, 0.0, 0.1]) + 0.15 * w),
    turn=vectors,
    twist=st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6).map(np.array),
    rates=st.lists(st.floats(-0.5, 0.5), min_size=12, max_size=12).map(np.array),
)
def test_the_cage_field_is_the_python_field(where, turn, twist, rates) -> None:
    """The box anywhere in and around the left cup (its ten boxes, flat patches)."""
    _agree(CAGE, _state(CAGE, CUP, where, turn, twist, rates), np.linspace(-1.0, 1.0, 12))


@settings(max_examples=60, deadline=None)
@given(
    where=vectors.map(lambda w: np.array([0.0, 0.0, -0.5]) + 0.06 * w),
    turn=vectors,
    twist=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6).map(np.array),
)
def test_a_fingertip_on_a_cylinder_is_the_python_field(where, turn, twist) -> None:
    """The sphere against the 300 kg cylinder's side or end (a sphere's one-point patch)."""
    robot = HAND.state(theta=HAND_THETA)
    state = _state(FINGERTIP, robot, where, turn, twist, np.full(6, 0.05))
    _agree(FINGERTIP, state, np.linspace(-50.0, 50.0, 6))


def test_an_interval_through_the_contact_is_the_python_interval() -> None:
    """The box 4 cm into the left cup, tumbling: the same steps accepted, the same end."""
    state = _state(CAGE, CUP, np.array([0.0, 0.0, 0.04]), np.array([0.1, 0.2, 0.0]),
                   np.array([0.1, 0.0, 0.0, 1.0, 0.0, 5.0]), np.zeros(12))  # fmt: skip
    torque = np.linspace(-1.0, 1.0, 12)
    compiled = CompliantScenePlant(CAGE, 1e-3, 1e-9).strike(state, torque, 0.05)
    python = CompliantScenePlant(CAGE, 1e-3, 1e-9, native=False).strike(state, torque, 0.05)
    assert compiled.steps == python.steps > 50 and compiled.peak_force > 10.0
    np.testing.assert_allclose(compiled.state.q, python.state.q, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(compiled.state.v, python.state.v, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(compiled.impulse, python.impulse, rtol=0.0, atol=1e-12)
    assert abs(compiled.peak_force - python.peak_force) < 1e-12 * python.peak_force


def test_without_the_module_or_for_another_shape_the_plant_is_python(monkeypatch) -> None:
    assert _shape_spec(coal.Capsule(0.1, 0.3), 1, pin.SE3.Identity()) is None
    assert _shape_spec(coal.Ellipsoid(0.1, 0.2, 0.3), 1, pin.SE3.Identity()) is None
    monkeypatch.setattr(gjmctl.capture.plant, "compiled", None)
    with pytest.warns(gjmctl.native.CompiledModuleWarning):
        assert CompliantScenePlant(CAGE).compiled is None
