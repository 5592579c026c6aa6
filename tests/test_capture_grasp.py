"""Grasping the 300 kg box with robot A's hand, and detumbling it with the transpose-GJM law.

* The closure: Pinocchio's ``impulseDynamics`` on the 6-D grasp Jacobian (a KKT solve) to
  1e-12 of the velocities; hand and box then move as one (relative twist below 1e-12); the
  momentum stays to 1e-12 relative; the energy lost is ½ (J_g v)ᵀ(J_g M⁻¹ J_gᵀ)⁻¹(J_g v)
  and is what the kinetic energy lost, to 1e-12.
* The switch to the grasped robot: its mass matrix is the scene's restricted to motions that
  keep the box on the hand, Sᵀ M S, to 1e-10 relative; its momentum and kinetic energy are the
  scene's after the grasp, to 1e-12.
* Detumbling: the box's 10°/s (5.4°/s once grasped) below 0.1°/s within 6 s (measured
  4.42 s) and below 1e-3 °/s at 40 s, every torque within the URDF's 1000 N·m, momentum
  kept to 1e-9 relative while the base turns (measured 12.8° in 40 s).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.capture.detumble import detumble
from gjmctl.capture.grasp import close_grasp, grasp_jacobian, grasped_robot
from gjmctl.control.transpose import TransposeLaw
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from tests.test_capture_impact import ROBOT, SCENE, momentum_change

#: Robot A's gains (sixdof_basic) times ten for the 300 kg heavier hand: μ 0.137 at the grasp.
GAINS = {"kL": 1500.0, "kA": 1500.0, "KL": 3000.0, "KA": 300.0}


def at_rest_beside_a_tumbling_box() -> PlantState:
    """Robot A at rest, its hand on the top face of the box, which spins 10°/s about (1,1,1)."""
    robot = ROBOT.state(theta=[0.1, 0.5, -0.3, 0.2, 0.4, 0.1])
    pin.forwardKinematics(ROBOT.model, ROBOT.data, robot.q)
    hand = pin.updateFramePlacement(ROBOT.model, ROBOT.data, ROBOT.frame_id).translation.copy()
    spin = np.deg2rad(10.0) * np.ones(3) / np.sqrt(3.0)
    box = SCENE.target.state(Pose(p=hand - np.array([0.0, 0.0, 0.75])), [0.0, 0.0, 0.0], spin)
    return SCENE.state(PlantState(np.asarray(robot.q), np.asarray(robot.v)), box)


def mass_matrix(model: pin.Model, q: np.ndarray) -> np.ndarray:
    matrix = pin.crba(model, model.createData(), q)
    return np.triu(matrix) + np.triu(matrix, 1).T


def test_closing_the_grasp_is_pinocchios_plastic_impulse() -> None:
    before = at_rest_beside_a_tumbling_box()
    grasp = close_grasp(SCENE, before)
    jacobian = grasp_jacobian(SCENE, before.q)
    theirs = pin.impulseDynamics(
        SCENE.model, SCENE.model.createData(), before.q, before.v, jacobian, 0.0
    )
    np.testing.assert_allclose(grasp.after.v, theirs, rtol=0.0, atol=1e-12 * np.abs(before.v).max())
    assert np.abs(jacobian @ grasp.after.v).max() < 1e-12  # they move as one
    assert momentum_change(before, grasp.after) < 1e-12
    inverse = np.linalg.inv(mass_matrix(SCENE.model, before.q))
    relative = jacobian @ before.v
    lost = 0.5 * relative @ np.linalg.solve(jacobian @ inverse @ jacobian.T, relative)
    assert grasp.energy_lost == pytest.approx(lost, rel=1e-12)
    drop = SCENE.kinetic_energy(before) - SCENE.kinetic_energy(grasp.after)
    assert drop == pytest.approx(lost, rel=1e-10)


def test_the_grasped_robot_is_the_scene_with_the_box_on_the_hand() -> None:
    grasp = close_grasp(SCENE, at_rest_beside_a_tumbling_box())
    robot, state = grasped_robot(SCENE, grasp.after)
    assert robot.total_mass == pytest.approx(ROBOT.total_mass + SCENE.target.mass)
    # S maps the robot's v to the scene's: the box's twist is the hand's, moved to the box
    pin.computeJointJacobians(SCENE.model, SCENE.data, grasp.after.q)
    pin.updateFramePlacements(SCENE.model, SCENE.data)
    hand = pin.getFrameJacobian(SCENE.model, SCENE.data, SCENE.hand, pin.LOCAL)[:, SCENE.robot_v]
    box_from_hand = SCENE.data.oMf[SCENE.target_frame].actInv(SCENE.data.oMf[SCENE.hand])
    spread = np.vstack([np.eye(ROBOT.model.nv), box_from_hand.action @ hand])
    expected = spread.T @ mass_matrix(SCENE.model, grasp.after.q) @ spread
    ours = mass_matrix(robot.model, state.q)
    assert np.abs(ours - expected).max() < 1e-10 * np.abs(expected).max()
    np.testing.assert_allclose(spread @ state.v, grasp.after.v, atol=1e-12)
    data = robot.model.createData()
    centroidal = pin.computeCentroidalMomentum(robot.model, data, state.q, state.v)
    scene = SCENE.momentum(grasp.after)
    np.testing.assert_allclose(
        centroidal.linear, scene.linear, atol=1e-12 * np.abs(scene.linear).max() + 1e-12
    )
    angular = centroidal.angular + np.cross(data.com[0], centroidal.linear)
    np.testing.assert_allclose(
        angular, scene.angular, rtol=0.0, atol=1e-11 * np.abs(scene.angular).max()
    )
    energy = pin.computeKineticEnergy(robot.model, data, state.q, state.v)
    assert energy == pytest.approx(SCENE.kinetic_energy(grasp.after), rel=1e-12)


def test_the_transpose_law_detumbles_the_box_within_the_torque_limits() -> None:
    grasp = close_grasp(SCENE, at_rest_beside_a_tumbling_box())
    robot, state = grasped_robot(SCENE, grasp.after)
    law = TransposeLaw(robot, **GAINS)
    assert law.damping_margin(robot.state_from_qv(state.q, state.v), 0.01) < 0.2
    run = detumble(robot, state, law, period=0.01, duration=40.0)
    assert np.rad2deg(run.object_rate[0]) == pytest.approx(5.41, abs=0.01)  # once grasped
    assert run.detumbled_at(np.deg2rad(0.1)) < 6.0
    assert np.rad2deg(run.object_rate[-1]) < 1e-3
    assert np.abs(run.torque).max() < 1000.0  # robot A's URDF effort
    scene = SCENE.momentum(grasp.after)
    assert run.momentum_drift < 1e-9 * max(np.abs(scene.linear).max(), np.abs(scene.angular).max())
    assert np.rad2deg(run.base_rotation[-1]) > 5.0  # the spin went into the base
