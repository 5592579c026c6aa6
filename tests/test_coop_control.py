"""Cooperative control: distributed laws, faults, coop scenarios.

Measured values (T = 0.01 s, held-torque RK4 plant) are stated next to each
tolerance.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from benchmarks.ring import ring_of_robots
from gjmctl.control import TransposeLaw
from gjmctl.coop import OBJECT_531, GraspError, RobotIndexError, ShareError, assemble, rim_grasp
from gjmctl.coop.control import DistributedLaw, measure
from gjmctl.coop.faults import Fault, check_faults
from gjmctl.coop.plant import CoopTorquePlant
from gjmctl.exceptions import FaultError, ScenarioError
from gjmctl.plant import PlantState
from gjmctl.sim import run_scenario
from gjmctl.sim.spec import load_scenario, parse_scenario
from gjmctl.trajectory import StationaryTarget

GAINS = dict(kL=3e4, kA=3e4, KL=[2e3, 2e3], KA=2e3)


@functools.cache
def run(name: str) -> gjmctl.RunRecord:
    return run_scenario(name)


def variant(name: str, *replacements: tuple[str, str]) -> gjmctl.RunRecord:
    """Run bundled scenario ``name`` with lines of its TOML replaced (``(old, new)`` pairs).

    (Keyword overrides cannot re-serialize the inline-table ``faults``.)
    """
    scenario = load_scenario(name)
    text = scenario.text
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    return run_scenario(parse_scenario(text, scenario.path))


FAULT = 'faults = [{ robot = 2, time = 2.5, mode = "limp" }]'


@functools.cache
def ring() -> gjmctl.coop.CooperativeSystem:
    return ring_of_robots(3).system


def test_coop_singular_passes_singularity_and_reaches_target():
    record = run("coop_singular")
    determinant = record["gjm_determinant"][:, 0]
    # Measured (path 2.25 m along −30°, 15 s): det J⁰ from 3.41 down to −0.82, 5 sign
    # changes from 10.53 s; none without the fault (tests/test_coop_fig13.py).
    assert np.any(np.diff(np.sign(determinant)) != 0)
    assert determinant.min() < 0.0 < determinant.max()
    # Measured final |e_L| = 1.3e-2 m at 15 s (robot 3 limp from 2.5 s; 2.8e-3 m without
    # the fault): robots 1 and 2 carry the disc alone and robot 1 is near-singular.
    assert np.linalg.norm(record["position_error"][-1]) < 2e-2
    broken = record["robot_broken"]
    assert broken[record["time"] < 2.5 - 1e-9, 2].max() == 0.0
    assert broken[record["time"] >= 2.5 - 1e-9, 2].min() == 1.0
    torque = record["torque_command"]
    assert np.all(torque[record["time"] >= 2.5 - 1e-9, 6:9] == 0.0)  # robot 3 gives nothing


def test_total_momentum_stays_zero():
    record = run("coop_singular")
    # Measured: |P| ≤ 6.1e-5 kg·m/s, |L| ≤ 2.3e-4 kg·m²/s (RK4 at h = T, peak torques ~3.6e3 N·m).
    assert np.abs(record["momentum_linear"]).max() < 1e-2
    assert np.abs(record["momentum_angular"]).max() < 1e-2


def test_tracking_law_tracks_better_than_basic_during_motion():
    # The motion lasts 10 s; measured peak |e_L| 7.0e-3 m (38) vs 2.6e-2 m (18).
    tracking = run_scenario("coop_tracking", simulation__duration=10.0)
    basic = run_scenario("coop_basic", simulation__duration=10.0)
    moving = tracking["time"] <= 10.0
    peak_tracking = np.linalg.norm(tracking["position_error"][moving], axis=1).max()
    peak_basic = np.linalg.norm(basic["position_error"][moving], axis=1).max()
    assert peak_tracking < 0.8 * peak_basic


def test_record_channels_and_meta():
    record = run("coop_singular")
    steps = record.steps
    assert record["gjm_determinant"].shape == (steps, 3)
    assert record["gjm_min_singular"].shape == (steps, 3)
    assert record["torque_command"].shape == (steps, 9)
    assert record["base_position"].shape == (steps, 3, 3)
    assert record["object_position"].shape == (steps, 3)
    assert record["object_rotation"].shape == (steps, 3, 3)
    robots = record.meta["robots"]
    assert [r["q_slice"] for r in robots] == [[0, 10], [10, 20], [20, 30]]
    # Each robot's own q reproduces its hand on the object's rim.
    system = ring()
    k = steps // 2
    tree = system.state_from_qv(record["tree_q"][k], record["tree_v"][k])
    for h, meta in enumerate(robots):
        single = system.robots[h]
        q = record["q"][k, slice(*meta["q_slice"])]
        hand = single.state_from_qv(q, np.zeros(single.model.nv)).frame_pose
        np.testing.assert_allclose(hand.position, tree.hand_pose(h).translation, atol=1e-9)


def test_robot_command_ignores_other_robots():
    system = ring()
    law = DistributedLaw(system, 0, TransposeLaw(system.robots[0], **GAINS), 0.33)
    target = StationaryTarget(np.eye(3), np.array([0.3, 0.2, 0.0])).target(0.0)
    pose = gjmctl.Pose.from_rpy((0.0, 0.0, 0.2), (0.1, -0.2, 0.0))
    thetas = [np.array([-0.8, 1.5, 0.8]), np.array([-0.7, 1.4, 0.9]), np.array([-0.9, 1.6, 0.7])]
    rates = [np.array([0.1, -0.2, 0.05]), np.array([0.3, 0.1, -0.2]), np.zeros(3)]
    first = system.state(pose, thetas, rates)
    # Robot 1's joints and rates perturbed; the object pose and twist and robot 0's joints kept.
    q, v = first.q.copy(), first.v.copy()
    for index in system.branch(1).q_indices:
        q[index] += 0.3
    for index in system.branch(1).v_indices:
        v[index] -= 0.4
    second = system.state_from_qv(q, v)
    assert not np.allclose(second.thetas[1], first.thetas[1])
    a = law.command(measure(first, 0), target)
    b = law.command(measure(second, 0), target)
    np.testing.assert_array_equal(a.torque, b.torque)
    assert np.abs(a.torque).max() > 1.0


def test_single_robot_law_matches_distributed_law_for_one_robot():
    """M = 1, A = E: Jʰ is the single-robot GJM, so the two laws give the same torque."""
    planar3 = gjmctl.load_robot("planar3")
    arm = gjmctl.load_robot("planar3_arm")
    disc = gjmctl.coop.ObjectBody.disc(mass=100.0, izz=200.0, diameter=4.0)
    system = assemble([arm], disc, [rim_grasp(np.pi, 2.0)])
    theta, rate = np.array([-0.8, 1.5, 0.8]), np.array([0.1, -0.1, 0.2])
    single = planar3.state(theta, rate)
    pose = single.frame_pose
    coop = system.state(gjmctl.Pose(pose.rotation, pose.position), [theta], [rate])
    target = StationaryTarget(np.eye(3), pose.position + np.array([0.5, -0.3, 0.0])).target(0.0)
    gains = dict(kL=5e4, kA=5e4, KL=[5e3, 5e3], KA=5e3)
    expected = TransposeLaw(planar3, **gains).command(single, target).torque
    got = DistributedLaw(system, 0, TransposeLaw(arm, **gains), 1.0).command(
        measure(coop, 0), target
    )
    np.testing.assert_allclose(got.torque, expected, rtol=1e-6, atol=1e-6)


def test_lock_holds_joints_and_keeps_momentum():
    system = ring()
    plant = CoopTorquePlant(system)
    rng = np.random.default_rng(3)
    thetas = [np.array([-0.8, 1.5, 0.8])] * 3
    rates = [rng.uniform(-0.3, 0.3, 3) for _ in range(3)]
    start = system.state(gjmctl.Pose(), thetas, rates)
    state = plant.lock(PlantState(start.q, start.v), [1])
    stopped = system.state_from_qv(state.q, state.v).tree.momentum
    # The impulse is internal: measured |h| ≈ 1e-12 right after the lock.
    np.testing.assert_allclose(np.concatenate([stopped.linear, stopped.angular]), 0, atol=1e-9)
    np.testing.assert_array_equal(plant.locked, plant.locked_indices([1]))
    torque = system.stack([np.array([50.0, -20.0, 5.0]), np.zeros(3), np.array([-10.0, 4.0, 1.0])])
    for _ in range(50):
        state = plant.advance(state, torque, 0.01)
    after = system.state_from_qv(state.q, state.v)
    np.testing.assert_array_equal(after.theta_dots[1], 0.0)
    np.testing.assert_allclose(after.thetas[1], start.thetas[1], atol=1e-12)
    momentum = after.tree.momentum
    # RK4 at h = 0.01 s: measured |h| ≤ 2e-6 after 0.5 s.
    np.testing.assert_allclose(np.concatenate([momentum.linear, momentum.angular]), 0, atol=1e-5)


def test_lock_mode_scenario_runs():
    record = variant(
        "coop_singular",
        (FAULT, 'faults = [{ robot = 2, time = 1.0, mode = "lock" }]'),
        ("duration = 15.0", "duration = 3.0"),
    )
    locked = record["time"] >= 1.0 - 1e-9
    np.testing.assert_array_equal(record["theta_dot"][locked, 6:9], 0.0)
    assert record.complete


# Bad input: each a clear GjmctlError.


@pytest.mark.parametrize("time", [-0.1, 20.5, float("nan")])
def test_breakdown_time_outside_the_run(time):
    with pytest.raises(FaultError, match="outside the run"):
        check_faults(ring(), [Fault(2, time)], 20.0)
    with pytest.raises(ScenarioError, match="outside the run"):
        variant("coop_singular", (FAULT, "faults = [{ robot = 2, time = 25.0 }]"))


def test_unknown_robot_index():
    with pytest.raises(RobotIndexError, match="valid robot indices: 0, 1, 2"):
        check_faults(ring(), [Fault(3, 1.0)], 20.0)
    with pytest.raises(RobotIndexError):
        DistributedLaw(ring(), 5, TransposeLaw(ring().robots[0], **GAINS))
    with pytest.raises(ScenarioError, match="unknown robot index 7"):
        variant("coop_singular", (FAULT, "faults = [{ robot = 7, time = 1.0 }]"))


def test_unknown_fault_mode():
    with pytest.raises(FaultError, match="valid modes: limp, lock"):
        check_faults(ring(), [Fault(0, 1.0, "explode")], 20.0)


def test_shares_not_summing_to_identity():
    with pytest.raises(ShareError, match="sum to E"):
        gjmctl.coop.check_shares(ring(), [0.3, 0.3, 0.3])
    with pytest.raises(ScenarioError, match="sum to E"):
        run_scenario("coop_basic", coop__shares=[0.3, 0.3, 0.3])


def test_grasp_not_on_the_object():
    arm = gjmctl.load_robot("planar3_arm")
    with pytest.raises(GraspError, match="does not put the hand on the object"):
        assemble([arm, arm], OBJECT_531, [rim_grasp(0.0, 1.5), rim_grasp(np.pi, 1.7)])
    with pytest.raises(ScenarioError, match="grasp_angles"):
        run_scenario("coop_basic", coop__grasp_angles=[0.0, 1.0])


def test_scenario_schema_rejects_unknown_coop_key():
    text = load_scenario("coop_basic").text.replace("robots = 3", "robots = 3\nwheels = 4")
    with pytest.raises(ScenarioError, match="unknown key 'wheels' in \\[coop\\]"):
        parse_scenario(text)


def test_coop_rejects_discrete_model_plant_and_inverse_law():
    # (velocity_servo is supported: tests/test_coop_velocity.py)
    with pytest.raises(ScenarioError, match="supports the 'torque' and 'velocity_servo' plants"):
        run_scenario("coop_basic", simulation__plant="discrete_model")
    with pytest.raises(ScenarioError, match="'transpose' \\(18\\) or 'tracking' \\(38\\)"):
        run_scenario("coop_basic", controller__law="inverse")


def test_divergence_keeps_partial_record(tmp_path):
    path = tmp_path / "diverged.npz"
    with pytest.raises(gjmctl.DivergenceError) as caught:
        run_scenario(
            "coop_basic",
            output=path,
            controller__kL=2e9,
            controller__kA=2e9,
            simulation__duration=3.0,
        )
    record = caught.value.record
    assert not record.complete and "diverged" in record.meta["status"]
    assert gjmctl.record.load_run(path).steps == record.steps


def test_distributed_law_rejects_other_task_rows():
    system = ring()
    six = gjmctl.load_robot("sixdof")
    with pytest.raises(gjmctl.GjmctlError, match="task rows"):
        DistributedLaw(system, 0, TransposeLaw(six, kL=1, kA=1, KL=1, KA=1))


def test_object_pose_helper_consistent():
    system = ring()
    state = system.state(gjmctl.Pose.from_rpy((0, 0, 0.3), (1, 2, 0)), [np.zeros(3) + 0.1] * 3)
    law = DistributedLaw(system, 1, TransposeLaw(system.robots[1], **GAINS))
    pose = law.poi_pose(measure(state, 1))
    np.testing.assert_allclose(pose.position, state.tree.frame_pose.position, atol=1e-12)
    np.testing.assert_allclose(pose.rotation, pin.rpy.rpyToMatrix(0, 0, 0.3), atol=1e-12)
