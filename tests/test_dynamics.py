"""The Pinocchio route to J*, H*, c* (gjmctl.dynamics) against independent references.

Tolerances: the explicit formulas and Pinocchio compute the same quantities
through different sums, so they agree to rounding: 1e-9 relative leaves three
orders of magnitude of headroom over the ~1e-13 observed for these mass
ratios (2000 kg base, 5 kg wrist links). Momentum is zero to 1e-12 of the
momentum scale Σ m_i |ṙ_i| (rounding of a 6×6 solve).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import SATELLITE, explicit_model, random_states, relative_error, robot_named

import gjmctl


def momentum_scale(robot: gjmctl.Robot, state: gjmctl.State) -> float:
    """Σ m_i |v_i| + |I_i ω_i|: the size of the momenta that cancel in a zero-momentum state."""
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, state.q, state.v)
    total = 0.0
    for index in range(1, model.njoints):
        momentum = model.inertias[index] * data.v[index]
        total += np.linalg.norm(momentum.linear) + np.linalg.norm(momentum.angular)
    return total


def test_gjm_and_reduced_inertia_equal_the_explicit_formulas(robot):
    reference = explicit_model(robot)
    for pose, state in random_states(robot):
        explicit = reference.quantities(pose, state.theta)
        assert relative_error(state.gjm, explicit.gjm) < 1e-9
        assert relative_error(state.reduced_inertia, explicit.reduced_inertia) < 1e-9
        assert relative_error(state.frame_pose.position, explicit.frame_position) < 1e-9
        assert relative_error(state.frame_pose.rotation, explicit.frame_rotation) < 1e-9


def test_gjm_maps_joint_rates_to_the_forward_kinematics_twist(robot):
    model, data = robot.model, robot.data
    for _, state in random_states(robot):
        pin.forwardKinematics(model, data, state.q, state.v)
        twist = pin.getFrameVelocity(model, data, robot.frame_id, pin.LOCAL_WORLD_ALIGNED).vector
        assert relative_error(state.gjm @ state.theta_dot, twist) < 1e-12


def test_reduced_kinetic_energy_equals_full_kinetic_energy(robot):
    for _, state in random_states(robot):
        reduced = 0.5 * state.theta_dot @ state.reduced_inertia @ state.theta_dot
        full = pin.computeKineticEnergy(robot.model, robot.data, state.q, state.v)
        assert reduced == pytest.approx(full, rel=1e-12)
        assert state.kinetic_energy == pytest.approx(full, rel=1e-12)


def test_reduced_inertia_is_symmetric_positive_definite(robot):
    for _, state in random_states(robot):
        inertia = state.reduced_inertia
        assert np.array_equal(inertia, inertia.T)
        assert np.linalg.eigvalsh(inertia).min() > 0.0


def test_reduced_dynamics_match_the_articulated_body_algorithm(robot):
    """H* θ̈ + c* = τ, with θ̈ from ABA (a different algorithm from CRBA and RNEA)."""
    rng = np.random.default_rng(3)
    for _, state in random_states(robot, count=20):
        tau = rng.uniform(-50.0, 50.0, robot.n)
        acceleration = pin.aba(robot.model, robot.data, state.q, state.v, np.r_[np.zeros(6), tau])
        residual = state.reduced_inertia @ acceleration[6:] + state.reduced_bias
        assert relative_error(residual, tau) < 1e-9


def test_built_state_has_zero_momentum_and_a_still_centre_of_mass(robot):
    for _, state in random_states(robot):
        scale = momentum_scale(robot, state)
        assert np.abs(state.momentum.linear).max() < 1e-12 * scale
        assert np.abs(state.momentum.angular).max() < 1e-12 * scale * (
            1 + np.abs(state.q[:3]).max()
        )
        jacobian = pin.jacobianCenterOfMass(robot.model, robot.data, state.q)
        assert np.abs(jacobian @ state.v).max() < 1e-12 * scale / robot.total_mass


def test_base_generalized_momentum_vanishes_with_the_centroidal_momentum(robot):
    """A_b⁻¹ A_m = M_bb⁻¹ M_bj, and M[:6] v = 0 ⇔ A_g v = 0 (§pinocchio-route)."""
    for _, state in random_states(robot, count=10):
        centroidal = pin.computeCentroidalMap(robot.model, robot.data, state.q)
        coupling = np.linalg.solve(centroidal[:, :6], centroidal[:, 6:])
        assert relative_error(state.coupling, coupling) < 1e-9
        scale = np.abs(state.mass_matrix @ np.abs(state.v)).max()
        assert np.abs(state.mass_matrix[:6] @ state.v).max() < 1e-12 * scale
        assert np.abs(centroidal @ state.v).max() < 1e-12 * scale * (1 + np.abs(state.q[:3]).max())


def frame_displacement(robot: gjmctl.Robot, state: gjmctl.State, dt: float) -> np.ndarray:
    """[Δp; log(R₊ Rᵀ)] of the controlled frame after one step q ⊕ v dt on the manifold."""
    moved = robot.state_from_qv(pin.integrate(robot.model, state.q, state.v * dt), state.v)
    start, end = state.frame_pose, moved.frame_pose
    rotation = pin.log3(end.rotation @ start.rotation.T)
    return np.r_[end.position - start.position, rotation]


def test_finite_difference_step_moves_the_frame_by_gjm_times_rates(robot):
    """Δx(dt) − J* θ̇ dt is O(dt²): halving dt quarters the residual."""
    for _, state in random_states(robot, count=10):
        predicted = state.gjm @ state.theta_dot
        residuals = [
            np.linalg.norm(frame_displacement(robot, state, dt) - predicted * dt)
            for dt in (1e-3, 5e-4)
        ]
        assert residuals[0] < 1e-3 * np.linalg.norm(predicted) * 1e-3 + 1e-15
        assert residuals[0] / residuals[1] == pytest.approx(4.0, rel=0.05)


def test_planar_gjm_is_rows_of_the_spatial_gjm_and_motion_stays_planar():
    planar = robot_named("planar3")
    spatial = robot_named("planar3", task="spatial")
    assert planar.rows == (0, 1, 5)
    for pose, state in random_states(planar):
        flat_pose = gjmctl.Pose(pin.rpy.rpyToMatrix(0.0, 0.0, pose.p[0]), pose.p * [1, 1, 0])
        planar_state = planar.state(state.theta, state.theta_dot, flat_pose)
        spatial_state = spatial.state(state.theta, state.theta_dot, flat_pose)
        assert np.array_equal(planar_state.gjm, spatial_state.gjm[[0, 1, 5]])
        # Out-of-plane base and frame motion is zero: v_z, ω_x, ω_y.
        scale = np.abs(spatial_state.v).max()
        assert np.abs(spatial_state.base_twist[[2, 3, 4]]).max() < 1e-12 * scale
        assert np.abs(spatial_state.frame_twist[[2, 3, 4]]).max() < 1e-12 * scale * 10


def test_heavy_base_gjm_tends_to_the_fixed_base_jacobian():
    """J* − J_fixed shrinks like 1/(base mass): ×1000 heavier base, ×1000 smaller gap.

    The gap is a/m + O(1/m²): at the real 2000 kg base the second-order term is
    about 1 % of the first (3 % allowed); from 2e6 kg on it is below 1e-5.
    """
    theta = np.array([0.3, -0.8, 1.1, -0.4, 0.9, 0.2])
    gaps = []
    for scale in (1.0, 1e3, 1e6):
        heavy = gjmctl.BaseBody(SATELLITE.mass * scale, np.multiply(SATELLITE.inertia, scale))
        robot = gjmctl.mount_arm("ur5", heavy)
        state = robot.state(theta)
        fixed = pin.computeFrameJacobian(
            robot.model, robot.data, state.q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED
        )[:, 6:]
        gaps.append(np.abs(state.gjm - fixed).max())
    assert gaps[0] > 1e-4  # a 2000 kg base is not yet a fixed base for a UR5
    assert gaps[0] / gaps[1] == pytest.approx(1e3, rel=0.03)
    assert gaps[1] / gaps[2] == pytest.approx(1e3, rel=1e-4)


def test_singularity_measures_are_consistent(robot):
    for _, state in random_states(robot, count=10):
        measures = state.singularity
        singular_values = np.linalg.svd(state.gjm, compute_uv=False)
        assert measures.smallest_singular_value == pytest.approx(singular_values.min())
        if state.gjm.shape[0] == state.gjm.shape[1]:
            assert abs(measures.determinant) == pytest.approx(measures.manipulability, rel=1e-9)
        else:  # √det of the smaller Gram matrix
            gram = min(state.gjm @ state.gjm.T, state.gjm.T @ state.gjm, key=len)
            expected = np.sqrt(np.linalg.det(gram))
            assert measures.manipulability == pytest.approx(expected, rel=1e-9)
