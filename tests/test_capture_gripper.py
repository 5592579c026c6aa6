"""A hand plate with fingers (``sixdof_gripper``): a bar drifting into its slot is caught.

``sixdof_gripper`` is robot A with three collision boxes on its hand: a palm facing the tool
axis and two fingers beside a 0.2 m slot (models/urdf/sixdof_gripper.urdf). A bar (a 50 kg
cylinder, 0.1 m across and 1 m long, its axis along the slot) drifts at 5 cm/s into the slot
while law (18) holds the hand; the grasp closes once it rests on the hand (the Tohoku
contact, relative speed below 1 cm/s). The fingers are what make it a gripper: a bar that
also drifts sideways at 2 cm/s meets a finger, is turned back into the slot and grasped on
the palm, where the fingertip sphere of ``sixdof_hand`` lets the same bar slide past. Through
every contact — a finger, the palm — the momentum of robot and bar is kept, and the palm's
line contact acts at its patch's centre, so the steps stay coarse.
"""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.contact import TOHOKU, CompliantContact
from gjmctl.capture.sequence import strike_and_grasp
from gjmctl.control.transpose import TransposeLaw
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

BAR = FreeTarget("cylinder", (0.05, 1.0), 50.0)
THETA = [0.1, 0.5, -0.3, 0.2, 0.4, 0.1]
GAINS = {"kL": 150.0, "kA": 150.0, "KL": [300.0, 150.0, 600.0], "KA": [10.0, 10.0, 50.0]}


def _run(model: str, sideways: float):
    robot = gjmctl.load_robot(model)
    scene = CaptureScene(robot, BAR)
    start = robot.state(theta=THETA)
    hand = start.frame_pose  # x: the tool axis, out of the palm; z: along the slot
    centre = hand.position + hand.rotation @ np.array([0.22, 0.0, 0.0])  # 2 cm off the tips
    drift = hand.rotation @ np.array([-0.05, sideways, 0.0])
    bar = BAR.state(Pose(hand.rotation, centre), velocity=drift)
    state = scene.state(PlantState(start.q, start.v), bar)
    run = strike_and_grasp(
        CompliantContact(scene, TOHOKU), state, lambda held: TransposeLaw(held, **GAINS),
        0.01, 6.0, holding=TransposeLaw(robot, **GAINS),
    )  # fmt: skip
    return scene, state, run


def test_the_gripper_is_robot_a_with_a_palm_and_two_fingers() -> None:
    robot = gjmctl.load_robot("sixdof_gripper")
    contact = CompliantContact(CaptureScene(robot, BAR), TOHOKU)
    sizes = sorted(tuple(2 * np.asarray(s.shape.halfSide)) for s in contact.hand_shapes)
    np.testing.assert_allclose(sizes, [(0.02, 0.3, 0.3), (0.15, 0.02, 0.3), (0.15, 0.02, 0.3)])
    sixdof = gjmctl.load_robot("sixdof")
    assert robot.total_mass == sixdof.total_mass and robot.n == sixdof.n


@pytest.mark.slow
def test_a_bar_drifting_straight_in_rests_on_the_palm_and_is_grasped() -> None:
    scene, start, run = _run("sixdof_gripper", 0.0)
    assert run.outcome == "grasped", run.outcome
    # 0.17 m at 5 cm/s: on the palm at 3.40 s, still on it 0.25 s later
    assert run.first_contact == pytest.approx(3.40) and run.grasp_time == pytest.approx(3.65)
    size = np.abs(np.concatenate(scene.momentum(start))).max()
    assert run.momentum_drift < 1e-9 * size
    _, _, tipped = _run("sixdof_hand", 0.0)  # the fingertip sphere is 5 cm further out
    assert (tipped.first_contact, tipped.grasp_time) == pytest.approx((2.41, 2.65))


@pytest.mark.slow
@pytest.mark.parametrize("sideways", [0.02, -0.02])
def test_the_fingers_turn_back_a_bar_drifting_sideways_that_the_fingertip_lets_pass(
    sideways,
) -> None:
    scene, start, gripped = _run("sixdof_gripper", sideways)
    assert gripped.outcome == "grasped", gripped.outcome
    assert gripped.first_contact == pytest.approx(2.51)  # a finger, before the palm
    assert gripped.grasp_time == pytest.approx(3.75, abs=0.015)  # 3.74 s and 3.76 s
    _, _, tipped = _run("sixdof_hand", sideways)
    assert tipped.outcome == "bounced" and np.isnan(tipped.grasp_time)
    size = np.abs(np.concatenate(scene.momentum(start))).max()
    assert gripped.momentum_drift < 1e-9 * size
