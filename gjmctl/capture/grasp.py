"""Closing the grasp: a plastic impulse that welds the target to the hand, and the robot after.

The grasp closes where the hand and the target are: their relative placement is frozen and
their relative twist, ``J_g v`` with ``J_g = J_hand − Ad(hand ← target) J_target`` (both
LOCAL frame Jacobians, so the difference is the target's twist seen in the hand frame),
is brought to zero by an impulsive wrench (docs/theory.md#grasp):

    v⁺ = v⁻ − M⁻¹ J_gᵀ (J_g M⁻¹ J_gᵀ)⁻¹ J_g v⁻,

the velocity closest to v⁻ in the kinetic-energy metric among those that move the two as
one. It is internal, so the momentum stays, and it loses
``½ (J_g v⁻)ᵀ (J_g M⁻¹ J_gᵀ)⁻¹ (J_g v⁻)`` of kinetic energy. After it the target is a
part of the hand: :func:`grasped_robot` is the robot whose URDF has the target fixed to the
hand's link at the grasp, so that every part of gjmctl that runs or draws a robot runs and
draws the grasped one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.scene import CaptureScene
from gjmctl.capture.target import FreeTarget
from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.exceptions import ModelError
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
    inverse = inverse_mass_matrix(scene.model, scene.data, state.q)
    relative = jacobian @ state.v
    impulse = -np.linalg.solve(jacobian @ inverse @ jacobian.T, relative)
    after = PlantState(state.q, state.v + inverse @ (jacobian.T @ impulse))
    return Grasp(after, impulse, -0.5 * float(relative @ impulse), relative)


def grasped_robot(scene: CaptureScene, state: PlantState) -> tuple[Robot, PlantState]:
    """The robot with the target welded to its hand, and its state (q, v) after the grasp.

    The grasped robot is built from the robot's URDF with one more link, the target (its
    inertia, and its box or cylinder as the visual), fixed to the hand's link at the
    placement it has in ``state``: Pinocchio merges it into the hand's body, and a
    playback draws it. Joints, frames and the controlled frame stay the robot's (the
    controlled frame now moves with the target); a frame ``target`` sits at the target's
    centre. ``state`` must be after :func:`close_grasp` (the target moving with the hand):
    its robot part is the grasped robot's state.

    Raises:
        ModelError: The controlled frame is not a link's own frame (the target needs a link
            to be fixed to).
    """
    robot, target = scene.robot, scene.target
    frame = scene.model.frames[scene.hand]
    if frame.type != pin.FrameType.BODY:
        raise ModelError(
            f"the hand frame {robot.frame_name!r} of {robot.name!r} is not a link's own frame: "
            "a grasped target is fixed to a link (control a link frame)"
        )
    pin.framesForwardKinematics(scene.model, scene.data, state.q)
    placement = scene.data.oMf[scene.hand].actInv(scene.data.oMf[scene.target_frame])
    urdf = _with_target(robot.urdf_xml, robot.frame_name, target, placement)
    grasped = Robot(
        urdf,
        robot.frame_name,
        robot.task,
        f"{robot.name} holding a {target.shape}",
        robot.source,
        robot.package_dirs,
    )
    return grasped, PlantState(state.q[scene.robot_q], state.v[scene.robot_v])


def _with_target(urdf: str, hand: str, target: FreeTarget, placement: pin.SE3) -> str:
    """The URDF text with the target as a link fixed to ``hand`` at ``placement``."""
    xyz = " ".join(repr(float(x)) for x in placement.translation)
    rpy = " ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(placement.rotation))
    if target.shape == "box":
        shape = f'<box size="{" ".join(repr(s) for s in target.size)}"/>'
    else:
        shape = f'<cylinder radius="{target.size[0]!r}" length="{target.size[1]!r}"/>'
    tensor = target.inertia
    ixx, iyy, izz, ixy, ixz, iyz = (
        repr(float(tensor[i, j])) for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    )
    link = f"""
  <link name="target">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{target.mass!r}"/>
      <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>{shape}</geometry>
    </visual>
  </link>
  <joint name="grasp" type="fixed">
    <parent link="{hand}"/>
    <child link="target"/>
    <origin xyz="{xyz}" rpy="{rpy}"/>
  </joint>
"""
    end = urdf.rindex("</robot>")
    return urdf[:end] + link + urdf[end:]
