"""The approach: robot A's hand follows the grasp point of the box tumbling at 10°/s, then grasps.

The box (1.0 × 1.0 × 1.5 m, 300 kg) tumbles at 10°/s about (1, 1, 1), its top face's centre
0.3 m under ``sixdof_hand``'s fingertip; the grasp frame is that centre with the hand's
attitude carried by the box. Law (38) with robot A's gains times 3 (α = 4, γ = 0.9) follows
it as the standoff closes over 4 s, T chosen by the design of the approach's configurations
(docs/theory.md#approach). The grasp closes on the Tohoku contact once the fingertip is on
the face and no longer sliding, and law (18) detumbles the box.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget, axisymmetric_attitude
from gjmctl.capture.approach import GraspApproach, quintic
from gjmctl.capture.contact import TOHOKU, CompliantContact
from gjmctl.capture.sequence import strike_and_grasp
from gjmctl.control.tracking import TrackingLaw
from gjmctl.control.transpose import TransposeLaw
from gjmctl.design.grasp_approach import approach_design
from gjmctl.exceptions import TrajectoryError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

ROBOT = gjmctl.load_robot("sixdof_hand")
SCENE = CaptureScene(ROBOT, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))
# A posture away from the wrist's singularity (θ5 = 0): from sixdof_capture's (θ5 = 0.4,
# σ_min(J*) 0.37 falling to 0.02) the wrist spins and the hand falls 0.6 m behind.
START = ROBOT.state(theta=[0.0, 0.8, -1.2, 0.0, 1.0, 0.0])
FACE, UP = np.array([0.0, 0.0, 0.75]), np.array([0.0, 0.0, 1.0])
SPIN = np.deg2rad(10.0) * np.ones(3) / np.sqrt(3.0)
BOX = SCENE.target.state(Pose(p=START.frame_pose.position - (0.75 + 0.05 + 0.3) * UP), spin=SPIN)
CLOSING = 4.0  # the standoff closes over 4 s
END = 0.03  # 2 cm into the face for the 5 cm fingertip: about the lag K_L v_d / k_L


def approach(period: float, horizon: float = 2 * CLOSING) -> GraspApproach:
    rotation = START.frame_pose.rotation
    return GraspApproach(SCENE.target, BOX, FACE, UP, rotation, 0.35, END, CLOSING, period, horizon)


def tracking(guide: GraspApproach) -> TrackingLaw:
    v_max, w_max = guide.max_speeds()
    gains = {"kL": 450.0, "kA": 450.0, "KL": [900.0, 450.0, 1800.0], "KA": [30.0, 30.0, 150.0]}
    return TrackingLaw(ROBOT, **gains, alphaL=4.0, alphaA=4.0, gammaL=0.9, gammaA=0.9,
                       v_max=v_max, w_max=w_max)  # fmt: skip


def test_the_grasp_frame_moves_with_the_flying_box_and_its_twist_is_its_pose_rate() -> None:
    period = 1e-3
    guide = approach(period, horizon=5.0)
    first = guide.at(0)  # the hand's own pose: the standoff starts where the hand is
    np.testing.assert_allclose(first.position, START.frame_pose.position, atol=1e-12)
    np.testing.assert_allclose(first.rotation, START.frame_pose.rotation, atol=1e-12)
    for time, standoff in ((0.0, 0.35), (CLOSING, END), (9.0, END)):  # at rest at both ends
        assert guide.standoff(time) == pytest.approx((standoff, 0.0), abs=1e-15)
    assert quintic(0.5) == (0.5, 1.875)
    inertia = SCENE.target.inertia  # diag(I1, I1, I3): the box is square about body z
    for k in (1, 1000, 2500, 4000, 4999):
        # the predicted flight is the free body's exact rotation (to the RK4's 1e-10)
        exact, _ = axisymmetric_attitude(inertia, np.eye(3), SPIN, k * period)
        flying = guide.flight[k]
        rotation = pin.Quaternion(flying.q[6], *flying.q[3:6]).toRotationMatrix()
        np.testing.assert_allclose(rotation, exact, atol=1e-9)
        # v_d, ω_d against central differences of p_d, A_d: their error is T²/6 of the
        # third derivative, below 1e-7 m/s here (the quintic's 0.28 m/s³ at most)
        before, now, after = guide.at(k - 1), guide.at(k), guide.at(k + 1)
        rate = (after.position - before.position) / (2 * period)
        np.testing.assert_allclose(now.linear_velocity, rate, atol=1e-6)
        turn = pin.log3(after.rotation @ before.rotation.T) / (2 * period)
        np.testing.assert_allclose(now.angular_velocity, turn, atol=1e-6)
        # the desired hand sits the standoff above the face's centre, carried by the box
        centre, standoff = flying.q[:3], guide.standoff(k * period)[0]
        np.testing.assert_allclose(now.position, centre + rotation @ (FACE + standoff * UP))


def test_law_38_at_the_designed_period_follows_the_grasp_point_grasps_and_detumbles() -> None:
    design = approach_design(ROBOT, tracking(approach(2e-3, CLOSING)), approach(2e-3, CLOSING),
                             PlantState(START.q, START.v))  # fmt: skip
    period = np.floor(design.suggested.period / 5e-4) * 5e-4  # 0.8 of T_max, to 0.5 ms
    assert 2e-3 <= period < design.largest.period < 4e-3  # T_max 3.6 ms for these gains
    guide = approach(period)

    def detumbling(robot):
        return TransposeLaw(robot, 1500.0, 1500.0, 3000.0, 300.0)

    contact = CompliantContact(SCENE, TOHOKU)
    start = SCENE.state(PlantState(START.q, START.v), BOX)
    run = strike_and_grasp(contact, start, detumbling, period, 2 * CLOSING, 0.01,
                           tracking(guide), guide.at)  # fmt: skip
    assert run.outcome == "grasped", run.outcome
    # the hand closes 0.3 m on the face's centre, moving at 0.11-0.20 m/s, in 4 s
    assert run.gap[0] == pytest.approx(0.3) and run.gap.min() < 0.0
    assert CLOSING - 0.2 < run.first_contact < run.grasp_time < CLOSING + 0.5
    assert run.contact_speed[-1] < 0.01 and run.peak_force < 20.0  # on it, gently
    size = np.abs(np.concatenate(SCENE.momentum(start))).max()
    assert size > 5.0 and run.momentum_drift < 1e-9 * size  # the box: 8.2 kg m^2/s
    rest = run.detumbling
    assert rest.detumbled_at(np.deg2rad(0.1)) < 6.0  # the box below 0.1°/s
    assert np.abs(rest.torque).max() < 1000.0  # the URDF's effort limit of every joint
    assert np.rad2deg(np.abs(rest.base_rotation).max()) < 2.0  # the base turns about 1°


def test_above_the_designed_period_the_same_approach_does_not_grasp() -> None:
    """sixdof_approach at T = 10 ms (2.8 T_max): the damping loop of law (38) is unstable.

    The hand shakes onto the face at 3.93 s and off it again: bounced, recorded (not an error)
    at 4.2 s; the run goes on to diverge at 5.3 s (joint rates above 1000 rad/s).
    """
    unstable = {"simulation.period": 0.01, "simulation.duration": 4.2}
    record = gjmctl.run(
        gjmctl.build(gjmctl.load_scenario("sixdof_approach").with_overrides(unstable))
    )
    capture = record.meta["capture"]
    assert record.complete and capture["outcome"] == "bounced"
    assert capture["first_contact"] == pytest.approx(3.93) and np.isnan(capture["grasp_time"])
    assert np.nanmax(record["damping_margin"]) > 2.0  # μ > 2: the sampled loop is unstable


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"normal": [0.0, 0.0, 0.0]}, "nonzero 3-vector"),
        ({"normal": [1.0, 0.0]}, "nonzero 3-vector"),
        ({"end": float("nan")}, "end standoff must be finite"),
        ({"duration": 0.0}, "duration must be positive"),
        ({"period": -1e-3}, "period must be positive"),
    ],
)
def test_a_bad_approach_is_refused_by_name(changes, words) -> None:
    arguments = {"target": SCENE.target, "state": BOX, "point": FACE, "normal": UP,
                 "hand_rotation": np.eye(3), "start": 0.35, "end": END, "duration": CLOSING,
                 "period": 0.01, "horizon": 1.0}  # fmt: skip
    with pytest.raises(TrajectoryError, match=words):
        GraspApproach(**{**arguments, **changes})
