"""Cooperative systems: tree assembly, constrained check, GJMs (42)–(46)."""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from benchmarks.ring import Ring, ring_of_robots
from gjmctl.coop import (
    OBJECT_531,
    ConstrainedSystem,
    GraspError,
    ObjectBody,
    RobotIndexError,
    ShareError,
    assemble,
    centralized_gjm_from_parts,
    check_shares,
    distributed_gjm,
    distributed_gjms,
    face_grasp,
    momentum_coefficients,
    object_momentum_coefficient,
    rim_grasp,
)
from gjmctl.coop.drawing import visual_model
from gjmctl.coop.plant import CoopTorquePlant
from gjmctl.integrator import lie_rk4_step
from gjmctl.plant import PlantState

THETA0 = np.array([-0.8, 1.5, 0.8])
SIXDOF_THETA0 = np.array([-0.5, -1.0, 2.0, 0.0, np.pi / 2 - 1.0, 0.0])


@functools.cache
def planar_ring(count: int = 3) -> Ring:
    return ring_of_robots(count)


@functools.cache
def sixdof_pair() -> gjmctl.coop.CooperativeSystem:
    """Two robot-A arms holding the 3.0 m disc: one at the rim from the side, one from above."""
    six = gjmctl.load_robot("sixdof")
    grasps = [
        gjmctl.Pose(pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0), np.array([1.5, 0.0, 0.0])),
        rim_grasp(np.pi, 1.5),
    ]
    return assemble([six, six], OBJECT_531, grasps)


def random_state(system, rng, spread=1.0, rate=0.5):
    thetas, rates = [], []
    for robot in system.robots:
        start = THETA0 if robot.n == 3 else SIXDOF_THETA0
        thetas.append(start + rng.uniform(-spread, spread, robot.n))
        rates.append(rng.uniform(-rate, rate, robot.n))
    pose = gjmctl.Pose(pin.rpy.rpyToMatrix(*rng.uniform(-0.5, 0.5, 3)), rng.uniform(-3, 3, 3))
    if system.task == "planar":
        pose = gjmctl.Pose.from_rpy((0.0, 0.0, rng.uniform(-np.pi, np.pi)), (*pose.p[:2], 0.0))
    return pose, system.state(pose, thetas, rates)


@functools.cache
def sixdof_box_pair() -> gjmctl.coop.CooperativeSystem:
    """Two robot-A arms holding a 300 kg 1.0 × 1.0 × 1.5 m box: on its top face, and its -x."""
    six = gjmctl.load_robot("sixdof")
    box = ObjectBody.box(300.0, (1.0, 1.0, 1.5))
    return assemble([six, six], box, [face_grasp("+z", box.size), face_grasp("-x", box.size)])


SYSTEMS = {
    "planar_ring3": lambda: planar_ring(3).system,
    "sixdof_pair": sixdof_pair,
    "sixdof_box_pair": sixdof_box_pair,
}


@pytest.fixture(params=sorted(SYSTEMS))
def system(request):
    return SYSTEMS[request.param]()


# --- the tree rooted at the object (§coop-tree) ----------------------------------------------


def test_tree_layout():
    system = planar_ring(3).system
    assert system.count == 3
    assert system.model.nv == 6 + 9 and system.model.nq == 7 + 9
    assert system.total_mass == pytest.approx(100.0 + 3 * 2105.0)
    for h, branch in enumerate(system.branches):
        # Rates of robot h are contiguous in v, θ̇ʰ_n first (the tree runs from the hand).
        assert branch.v_range == slice(6 + 3 * h, 9 + 3 * h)
        assert branch.v_indices == (8 + 3 * h, 7 + 3 * h, 6 + 3 * h)
        assert system.model.frames[branch.hand_frame_id].name == f"r{h}/hand"
        assert system.model.frames[branch.base_frame_id].name == f"r{h}/base"
    per_robot = [np.array([1.0, 2.0, 3.0]) * (h + 1) for h in range(3)]
    stacked = system.stack(per_robot)
    for a, b in zip(system.split(stacked), per_robot, strict=True):
        np.testing.assert_array_equal(a, b)


def test_visual_model_places_every_robot_visual():
    system = planar_ring(3).system
    visuals = visual_model(system)
    robot = system.robots[0]
    single = pin.buildGeomFromUrdfString(robot.model, robot.urdf_xml, pin.GeometryType.VISUAL)
    assert len(visuals.geometryObjects) == 1 + 3 * len(single.geometryObjects)
    state = system.state(gjmctl.Pose.from_rpy((0, 0, 0.4), (1, 2, 0)), [THETA0, -THETA0, THETA0])
    data = visuals.createData()
    pin.updateGeometryPlacements(system.model, system.data, visuals, data, state.q)
    names = [g.name for g in visuals.geometryObjects]
    for h in range(3):
        q = np.concatenate([pin.SE3ToXYZQUAT(state.base_pose(h)), state.thetas[h]])
        single_data = single.createData()
        pin.updateGeometryPlacements(robot.model, robot.data, single, single_data, q)
        for i, item in enumerate(single.geometryObjects):
            placed = data.oMg[names.index(f"r{h}/{item.name}")]
            np.testing.assert_allclose(
                placed.homogeneous, single_data.oMg[i].homogeneous, atol=1e-12
            )


def test_reversed_chains_reproduce_each_robot(system):
    """Tree angles are the robots' angles: hand pose and hand twist from each robot's own FK."""
    rng = np.random.default_rng(3)
    for _ in range(5):
        _, state = random_state(system, rng)
        for h, robot in enumerate(system.robots):
            base = state.base_pose(h)
            q = np.concatenate([pin.SE3ToXYZQUAT(base), state.thetas[h]])
            v = np.concatenate([state.base_twist(h), state.theta_dots[h]])
            single = robot.state_from_qv(q, v)
            hand = state.hand_pose(h)
            np.testing.assert_allclose(single.frame_pose.position, hand.translation, atol=1e-12)
            np.testing.assert_allclose(single.frame_pose.rotation, hand.rotation, atol=1e-12)
            # The hand sits at its grasp pose on the object.
            grasp = state.object_pose * system.grasps[h].to_se3()
            np.testing.assert_allclose(grasp.homogeneous, hand.homogeneous, atol=1e-12)
            pin.forwardKinematics(system.model, system.data, state.q, state.v)
            twist = pin.getFrameVelocity(
                system.model, system.data, system.branches[h].hand_frame_id, pin.LOCAL_WORLD_ALIGNED
            ).vector
            np.testing.assert_allclose(single.frame_twist, twist, atol=1e-12)


def test_inertias_carried_over(system):
    """CoM and kinetic energy of the tree = object + Σ each robot's own (its own model)."""
    rng = np.random.default_rng(4)
    obj = system.obj
    for _ in range(5):
        _, state = random_state(system, rng)
        com = obj.mass * state.object_pose.translation
        nu = state.v[:6]
        energy = 0.5 * nu @ obj.spatial_inertia.matrix() @ nu
        for h, robot in enumerate(system.robots):
            q = np.concatenate([pin.SE3ToXYZQUAT(state.base_pose(h)), state.thetas[h]])
            v = np.concatenate([state.base_twist(h), state.theta_dots[h]])
            single = robot.state_from_qv(q, v)
            com = com + robot.total_mass * single.center_of_mass
            energy += single.kinetic_energy
        np.testing.assert_allclose(state.tree.center_of_mass, com / system.total_mass, atol=1e-12)
        assert state.tree.kinetic_energy == pytest.approx(energy, rel=1e-12)
        # Zero momentum by construction (A2).
        momentum = np.concatenate(state.tree.momentum)
        assert np.abs(momentum).max() < 1e-9 * np.sqrt(2 * energy * system.total_mass)


def _rk4(model, q, v, t, dt, accel):
    """One classical RK4 step through pin.integrate, for the tree-against-constrained check.

    Both models are stepped by this same scheme, so the check compares their
    dynamics, not the integrator (the plants use gjmctl.integrator).
    """
    a1 = accel(q, v, t)
    v2 = v + 0.5 * dt * a1
    a2 = accel(pin.integrate(model, q, 0.5 * dt * v), v2, t + 0.5 * dt)
    v3 = v + 0.5 * dt * a2
    a3 = accel(pin.integrate(model, q, 0.5 * dt * v2), v3, t + 0.5 * dt)
    v4 = v + dt * a3
    a4 = accel(pin.integrate(model, q, dt * v3), v4, t + dt)
    q_next = pin.integrate(model, q, dt / 6 * (v + 2 * v2 + 2 * v3 + v4))
    return q_next, v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


def _torques(system, t):
    return [
        np.array(
            [40.0 * np.sin(t + h), -30.0 * np.cos(2 * t), 5.0 * np.sin(3 * t + h)] + [0.0] * 3
        )[: robot.n]
        + (np.array([0.0] * 3 + [1.0, -1.0, 0.5]) * np.cos(t))[: robot.n]
        for h, robot in enumerate(system.robots)
    ]


@pytest.mark.parametrize(
    ("baumgarte", "drift_tolerance"),
    [((0.0, 0.0), 2e-7), ((100.0, 20.0), 3e-8)],
    ids=["no_baumgarte", "baumgarte"],
)
def test_tree_matches_constrained_formulation(system, baumgarte, drift_tolerance):
    """Same torques, 2 s, RK4 at 2 ms on both models: same object pose and joint angles.

    The two models share no code path for the dynamics (ABA on the reversed
    tree vs. the KKT system of constraintDynamics on M + 1 free bodies) and
    have different coordinates, so they agree only up to the integrators'
    truncation error and the constraint drift (measured: 4e-10–1e-8 for
    motions of ~0.4 rad). Tolerance: 1e-7 rad / m on the object pose and joint
    angles. Grasp drift measured 6e-9 (planar) / 5e-8 (spatial) without
    Baumgarte, 2e-9 / 7e-9 with K_p = 100, K_d = 20; momentum stays below
    1e-9 of sqrt(2 E_kin m_total) in both.
    """
    rng = np.random.default_rng(5)
    _, start = random_state(system, rng, spread=0.3, rate=0.1)
    constrained = ConstrainedSystem(system, baumgarte=baumgarte)
    qt, vt = start.q.copy(), start.v.copy()
    qc, vc = constrained.from_tree(start)
    assert constrained.constraint_error(qc).max() < 1e-12
    momentum_scale = np.sqrt(2 * start.tree.kinetic_energy * system.total_mass)
    assert np.abs(constrained.momentum(qc, vc)).max() < 1e-9 * momentum_scale

    def tree_accel(q, v, t):
        tau = np.concatenate([np.zeros(6), system.stack(_torques(system, t))])
        return pin.aba(system.model, system.data, q, v, tau)

    def constrained_accel(q, v, t):
        return constrained.acceleration(q, v, constrained.torque_vector(_torques(system, t)))

    dt, t = 0.002, 0.0
    for _ in range(1000):
        qt, vt = _rk4(system.model, qt, vt, t, dt, tree_accel)
        qc, vc = _rk4(constrained.model, qc, vc, t, dt, constrained_accel)
        t += dt
    end = system.state_from_qv(qt, vt)
    moved = max(np.abs(a - b).max() for a, b in zip(end.thetas, start.thetas, strict=True))
    assert moved > 0.05  # the torques did move the system
    pose_error = pin.log6(end.object_pose.inverse() * constrained.object_pose(qc)).vector
    assert np.abs(pose_error).max() < 1e-7
    for a, b in zip(end.thetas, constrained.joint_angles(qc), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-7)
    # The grasps hold and the total momentum stays zero in both formulations.
    assert constrained.constraint_error(qc).max() < drift_tolerance
    scale = np.sqrt(2 * end.tree.kinetic_energy * system.total_mass)
    assert np.abs(np.concatenate(end.tree.momentum)).max() < 1e-8 * scale
    assert np.abs(constrained.momentum(qc, vc)).max() < 1e-8 * scale


def test_coop_torque_plant_runs_rk4_on_pin_aba_compiled(system):
    """Without locked robots the coop plant steps the tree in the compiled loop (gjmctl._native).

    Against the Python Lie-group RK4 (gjmctl.integrator) driving pin.aba, 10 steps
    of 2 ms: the same stages, only compiled (rounding, measured ≤ 5e-16 relative;
    asserted 1e-12). A pickled copy rebuilds the loop and steps the same.
    """
    rng = np.random.default_rng(11)
    _, start = random_state(system, rng, spread=0.3, rate=0.1)
    torque = system.stack(_torques(system, 0.3))
    plant = CoopTorquePlant(system, max_step=0.002)
    compiled = plant.advance(PlantState(start.q, start.v), torque, 0.02)
    generalized = np.concatenate([np.zeros(6), torque])
    q, v = start.q, start.v
    for _ in range(10):
        q, v = lie_rk4_step(
            system.model,
            q,
            v,
            0.002,
            lambda q, v: (v, pin.aba(system.model, system.data, q, v, generalized)),
        )
    scale = np.abs(v).max()
    assert np.abs(compiled.v - v).max() < 1e-12 * scale
    assert np.abs(pin.difference(system.model, compiled.q, q)).max() < 1e-12
    assert np.abs(v - start.v).max() > 1e-3 * scale  # the torques did act
    copy = pickle.loads(pickle.dumps(plant))
    again = copy.advance(PlantState(start.q, start.v), torque, 0.02)
    np.testing.assert_array_equal(again.v, compiled.v)


# --- the centralized and distributed GJMs (§centralized-gjm, §distributed-gjm) ---------------


def test_centralized_gjm_matches_forward_kinematics(system):
    """ξ_int = J_c θ̇_c equals the poi twist from FK at zero momentum (eqs. (41)(42))."""
    rng = np.random.default_rng(6)
    for _ in range(10):
        _, state = random_state(system, rng)
        jc = state.centralized_gjm
        assert jc.shape == (len(system.rows), sum(r.n for r in system.robots))
        np.testing.assert_allclose(jc @ state.theta_dot_c, state.poi_twist, atol=1e-10)
        # (42)(43) assembled from the per-body parts gives the same matrix.
        np.testing.assert_allclose(centralized_gjm_from_parts(state), jc, atol=1e-10)


def test_distributed_gjms_consistent_with_centralized(system):
    """If every θ̇ʰ satisfies (45) for one common ξ_int, the centralized (42) returns that ξ_int."""
    rng = np.random.default_rng(7)
    for shares in (None, [1.0 / system.count] * system.count, "uneven"):
        if shares == "uneven":
            weights = rng.uniform(0.2, 1.0, (system.count, 6))
            shares = list(weights / weights.sum(axis=0))
        pose, state = random_state(system, rng)
        gjms = distributed_gjms(state, shares)
        matrices = check_shares(system, shares)
        xi = rng.uniform(-0.2, 0.2, len(system.rows))
        rates = []
        for h, gjm in enumerate(gjms):
            rates_h = np.linalg.lstsq(gjm.gjm, xi, rcond=None)[0]
            rates.append(rates_h)
            # (45) holds with the full 6-D ξ_int (out-of-plane rows zero for planar robots).
            full_xi = gjm.full @ rates_h
            np.testing.assert_allclose(full_xi[list(system.rows)], xi, atol=1e-10)
            xi_0 = np.linalg.solve(gjmctl.coop.poi_matrix(system, state.object_pose), full_xi)
            residual = gjm.H_tilde @ xi_0 + gjm.H_hm @ rates_h
            np.testing.assert_allclose(residual, 0.0, atol=1e-8)
            # Per robot measures.
            sigma = np.linalg.svd(gjm.gjm, compute_uv=False)[-1]
            assert gjm.smallest_singular_value == pytest.approx(sigma)
            if gjm.gjm.shape[0] == gjm.gjm.shape[1]:
                assert gjm.determinant == pytest.approx(np.linalg.det(gjm.gjm))
            # H̃_hs = H_hs + A_h H_0s, the parts built from robot h and the object only (43).
            parts = momentum_coefficients(system, h, state.object_pose, state.thetas[h])
            h_0s = object_momentum_coefficient(system, state.object_pose)
            np.testing.assert_allclose(gjm.H_tilde, parts.H_hs + matrices[h] @ h_0s, atol=1e-9)
            np.testing.assert_allclose(gjm.H_hm, parts.H_hm, atol=1e-12)
        if system.task == "planar":
            common = system.state(pose, state.thetas, rates)
            np.testing.assert_allclose(common.centralized_gjm @ common.theta_dot_c, xi, atol=1e-10)
            np.testing.assert_allclose(common.poi_twist, xi, atol=1e-10)


def test_single_robot_distributed_gjm_is_planar3_gjm():
    """M = 1, A_1 = E: J¹ (and J_c) equal the GJM of planar3 (robot B holding the disc)."""
    arm = gjmctl.load_robot("planar3_arm")
    disc = ObjectBody.disc(mass=100.0, izz=200.0, diameter=4.0)  # planar3.urdf's disc
    one = assemble([arm], disc, [rim_grasp(np.pi, 2.0)])  # centre 2.0 m beyond the hand tip
    planar3 = gjmctl.load_robot("planar3")
    rng = np.random.default_rng(8)
    for _ in range(10):
        theta = rng.uniform(-np.pi, np.pi, 3)
        pose = gjmctl.Pose.from_rpy((0.0, 0.0, rng.uniform(-np.pi, np.pi)), (1.0, -2.0, 0.0))
        state = one.state(pose, [theta])
        base = state.base_pose(0)
        reference = planar3.state(theta, base_pose=gjmctl.Pose(base.rotation, base.translation))
        np.testing.assert_allclose(
            reference.frame_pose.position, state.object_pose.translation, atol=1e-12
        )
        gjm = distributed_gjm(one, 0, state.object_pose, theta, share=1.0)
        scale = np.abs(reference.gjm).max()
        assert np.abs(gjm.gjm - reference.gjm).max() < 1e-12 * scale
        assert np.abs(state.centralized_gjm - reference.gjm).max() < 1e-12 * scale
        assert gjm.determinant == pytest.approx(reference.singularity.determinant, rel=1e-10)


def test_ring_generator():
    for count in (1, 2, 5):
        ring = planar_ring(count) if count == 3 else ring_of_robots(count)
        system = ring.system
        assert system.count == count
        state = system.state(ring.object_pose, ring.thetas)
        for h in range(count):
            hand = state.hand_pose(h).translation
            assert np.linalg.norm(hand[:2]) == pytest.approx(OBJECT_531.radius)
            angle = np.arctan2(hand[1], hand[0]) % (2 * np.pi)
            assert angle == pytest.approx((2 * np.pi * h / count) % (2 * np.pi), abs=1e-12)
        gjms = distributed_gjms(state)
        assert all(np.isfinite(g.determinant) and g.smallest_singular_value > 0 for g in gjms)


# --- bad input -------------------------------------------------------------------------------


def test_grasp_off_the_object_is_rejected():
    arm = gjmctl.load_robot("planar3_arm")
    far = gjmctl.Pose(p=np.array([OBJECT_531.radius + 0.1, 0.0, 0.0]))
    with pytest.raises(GraspError, match=r"robot 1 does not put the hand on the object"):
        assemble([arm, arm], OBJECT_531, [rim_grasp(0.0, OBJECT_531.radius), far])
    inside = gjmctl.Pose(p=np.array([0.2, 0.0, 0.0]))
    with pytest.raises(GraspError, match=r"rim is at radius 1\.5"):
        assemble([arm], OBJECT_531, [inside])
    above = rim_grasp(0.0, OBJECT_531.radius, z=1.0)
    with pytest.raises(GraspError):
        assemble([arm], OBJECT_531, [above])
    with pytest.raises(GraspError, match="one grasp pose per robot"):
        assemble([arm, arm], OBJECT_531, [rim_grasp(0.0, OBJECT_531.radius)])
    assert issubclass(GraspError, gjmctl.GjmctlError)


def test_shares_must_sum_to_identity():
    state = planar_ring(3).system.state(gjmctl.Pose(), [THETA0] * 3)
    with pytest.raises(ShareError, match="sum to E"):
        distributed_gjms(state, [0.33, 0.33, 0.33])
    with pytest.raises(ShareError, match="one share"):
        distributed_gjms(state, [0.5, 0.5])
    with pytest.raises(ShareError, match="diagonal"):
        distributed_gjms(state, [np.ones((6, 6)) / 3] * 3)
    gjms = distributed_gjms(state, [0.33, 0.33, 0.34])  # the paper's shares
    assert len(gjms) == 3
    assert issubclass(ShareError, gjmctl.GjmctlError)


def test_unknown_robot_index():
    system = planar_ring(3).system
    for bad in (3, -1, "1", 1.0):
        with pytest.raises(RobotIndexError, match="valid robot indices: 0, 1, 2"):
            system.branch(bad)
    with pytest.raises(RobotIndexError):
        distributed_gjm(system, 7, pin.SE3.Identity(), THETA0)
    state = system.state(gjmctl.Pose(), [THETA0] * 3)
    with pytest.raises(RobotIndexError):
        state.hand_pose(5)
    assert issubclass(RobotIndexError, gjmctl.GjmctlError)


def test_bad_vectors_and_objects():
    system = planar_ring(3).system
    with pytest.raises(gjmctl.StateError, match="one vector per robot"):
        system.state(gjmctl.Pose(), [THETA0] * 2)
    with pytest.raises(gjmctl.StateError, match="robot 1"):
        system.state(gjmctl.Pose(), [THETA0, THETA0[:2], THETA0])
    with pytest.raises(gjmctl.ModelError, match="mass"):
        ObjectBody(mass=-1.0, inertia=(1.0, 1.0, 1.0), radius=1.0)
    with pytest.raises(gjmctl.ModelError, match="positive definite"):
        ObjectBody(mass=1.0, inertia=(1.0, -1.0, 1.0), radius=1.0)
    with pytest.raises(GraspError, match="positive whole number"):
        ring_of_robots(0)
