"""A capture in sequence: the box drifts into robot A's fingertip, then grasped, bounced or missed.

The box (300 kg, tumbling at 10°/s) rises at 5 cm/s into ``sixdof_hand``'s fingertip, 2 cm
away at the start, on the Tohoku contact; law (18) with robot A's gains holds the hand until
the grasp. Spun about the face's normal, the contact point stops sliding and the grasp closes
(at 0.71 s, 0.31 s after the first touch); spun about (1, 1, 1), the face slides by at 7 cm/s
and the box bounces off; moving away, it is missed. Each is an outcome, not an error, and
momentum is kept through the contact and the grasp (to 1e-9 of its size).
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

ROBOT = gjmctl.load_robot("sixdof_hand")
SCENE = CaptureScene(ROBOT, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))
START = ROBOT.state(theta=[0.1, 0.5, -0.3, 0.2, 0.4, 0.1])
UP = np.array([0.0, 0.0, 1.0])
HOLD = TransposeLaw(ROBOT, 150.0, 150.0, [300.0, 150.0, 600.0], [10.0, 10.0, 50.0])


def sequence(axis, speed: float = 0.05, duration: float = 2.0):
    spin = np.deg2rad(10.0) * np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    below = START.frame_pose.position - (0.05 + 0.75 + 0.02) * UP  # face 2 cm under the tip
    box = SCENE.target.state(Pose(p=below), velocity=speed * UP, spin=spin)
    state = SCENE.state(PlantState(START.q, START.v), box)

    def detumbling(robot):
        return TransposeLaw(robot, 1500.0, 1500.0, 3000.0, 300.0)

    run = strike_and_grasp(
        CompliantContact(SCENE, TOHOKU), state, detumbling, 0.01, duration, holding=HOLD
    )
    return state, run


def test_a_box_spun_about_the_faces_normal_is_grasped_and_momentum_kept() -> None:
    before, run = sequence([0.0, 0.0, 1.0])
    assert run.outcome == "grasped" and run.detumbling is not None
    assert run.first_contact == pytest.approx(0.40) and run.grasp_time == pytest.approx(0.71)
    touching = np.isfinite(run.contact_speed)
    assert not touching[0] and touching[-1] and run.contact_speed[-1] < 0.01  # closed on it
    assert 0.0 < run.peak_force < 20.0  # the soft Tohoku contact: about 10 N
    # the contact's forces and the grasp's impulse are internal: the scene's momentum at the
    # start is the grasped robot's, through the contact, the closure and the detumbling
    start = SCENE.momentum(before)
    size = max(np.abs(start.linear).max(), np.abs(start.angular).max())
    assert size > 10.0 and run.momentum_drift < 1e-9 * size


def test_a_sliding_face_bounces_off_and_a_receding_box_is_missed() -> None:
    _, slid = sequence([1.0, 1.0, 1.0])
    assert slid.outcome == "bounced" and np.isnan(slid.grasp_time) and slid.detumbling is None
    assert np.nanmin(slid.contact_speed) > 0.05 and slid.peak_force > 0.0
    assert slid.momentum_drift < 1e-9 * 100.0
    _, gone = sequence([0.0, 0.0, 1.0], speed=-0.05)
    assert gone.outcome == "missed" and np.isnan(gone.first_contact) and gone.peak_force == 0.0
    assert np.isnan(gone.contact_speed).all() and not gone.impulse.any()
