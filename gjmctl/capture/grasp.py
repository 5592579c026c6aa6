"""Closing the grasp: a plastic impulse that welds the target to the hand, and the robot after.

The grasp closes where the hand and the target are: their relative placement is frozen and
their relative twist, ``J_g v`` with ``J_g = J_hand − Ad(hand ← target) J_target`` (both
LOCAL frame Jacobians, so the difference is the target's twist seen in the hand frame),
is brought to zero by an impulsive wrench (docs/theory.md#grasp):

    v⁺ = v⁻ − M⁻¹ J_gᵀ (J_g M⁻¹ J_gᵀ)⁻¹ J_g v⁻,

the velocity closest to v⁻ in the kinetic-energy metric among those that move the two as
one. It is internal, so the momentum stays, and it loses
``½ (J_g v⁻)ᵀ (J_g M⁻¹ J_gᵀ)⁻¹ (J_g v⁻)`` of kinetic energy. After it the target is a
part of the hand: :func:`grasped_robot` is the robot whose hand body carries the target's
inertia at the grasp, so that every part of gjmctl that runs a robot runs the grasped one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.scene import CaptureScene
from gjmctl.plant import PlantState
from gjmctl.robot import Robot


class Grasp(NamedTuple):
    """What closing the grasp did."""

    after: PlantState
    """The scene's state just after: the same q, hand and target moving as one."""
    impulse: np.ndarray
    """The impulsive wrench on the hand [N·s; N·m·s], hand frame, shape (6,)."""
    energy_lost: float
    """Kinetic energy the closure took [J]."""
    relative_twist: np.ndarray
    """The target's twist relative to the hand before, hand frame [m/s; rad/s], shape (6,)."""


def grasp_jacobian(scene: CaptureScene, q: np.ndarray) -> np.ndarray:
    """J_g, shape (6, nv): J_g v is the hand's twist minus the target's, in the hand frame."""
    model, data = scene.model, scene.data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    hand = pin.getFrameJacobian(model, data, scene.hand, pin.LOCAL)
    target = pin.getFrameJacobian(model, data, scene.target_frame, pin.LOCAL)
    hand_from_target = data.oMf[scene.hand].actInv(data.oMf[scene.target_frame])
    return hand - hand_from_target.action @ target


def close_grasp(scene: CaptureScene, state: PlantState) -> Grasp:
    """The plastic closure at the scene's present placement (module doc)."""
    jacobian = grasp_jacobian(scene, state.q)
    inverse = pin.computeMinverse(scene.model, scene.data, state.q)
    inverse = np.triu(inverse) + np.triu(inverse, 1).T  # Pinocchio fills the upper triangle
    relative = jacobian @ state.v
    impulse = -np.linalg.solve(jacobian @ inverse @ jacobian.T, relative)
    after = PlantState(state.q, state.v + inverse @ (jacobian.T @ impulse))
    return Grasp(after, impulse, -0.5 * float(relative @ impulse), relative)


def grasped_robot(scene: CaptureScene, state: PlantState) -> tuple[Robot, PlantState]:
    """The robot with the target welded to its hand, and its state (q, v) after the grasp.

    The hand's body takes the target's inertia at the placement it has in ``state``; the
    joints, frames and controlled frame stay the robot's (the controlled frame now moves
    with the target). ``state`` must be after :func:`close_grasp` (the target moving with
    the hand): its robot part is the grasped robot's state.
    """
    robot = scene.robot
    model = robot.model.copy()
    frame = scene.model.frames[scene.hand]
    pin.framesForwardKinematics(scene.model, scene.data, state.q)
    joint = scene.data.oMi[frame.parentJoint]
    target_in_joint = joint.actInv(scene.data.oMf[scene.target_frame])
    target = pin.Inertia(scene.target.mass, np.zeros(3), scene.target.inertia)
    model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + target_in_joint.act(
        target
    )
    return robot.with_model(model), PlantState(state.q[scene.robot_q], state.v[scene.robot_v])
