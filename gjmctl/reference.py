"""Umetani & Yoshida's formulas, written out in plain NumPy (eqs. (1)(2)(4)).

This is the independent reference for the Pinocchio route in
:mod:`gjmctl.dynamics`, and the baseline of the benchmarks. It shares nothing
with it but the URDF text: the file is parsed by yourdfpy, the kinematics are
walked link by link here, and every quantity is assembled from link CoM
positions r_i, joint positions p_j and axes k_j, masses m_i and world
inertias I_i, as the paper writes them:

* (1) ``J_s = [[E, −(p_E − r_0)~], [0, E]]``,
  ``J_m = [k_j × (p_E − p_j); k_j]`` over the joints that move E;
* (2) ``[P; L] = H_s [v_0; ω_0] + H_m θ̇``, momentum about the inertial origin;
* (4) ``J* = J_m − J_s H_s⁻¹ H_m``;
* H* as the Schur complement of the base block of the mass matrix
  ``M = Σ_i m_i J_viᵀ J_vi + J_ωiᵀ I_i J_ωi`` built from link Jacobians.

Here r_0 is the base link's frame origin and ``[v_0; ω_0]`` its velocity in
world axes; J* and H* do not depend on that choice.
"""

from __future__ import annotations

import io
from typing import NamedTuple

import numpy as np
import yourdfpy

from gjmctl.pose import Pose
from gjmctl.pose_error import skew


class ExplicitQuantities(NamedTuple):
    """Quantities of the explicit formulas at one configuration."""

    gjm: np.ndarray
    """J* (eq. (4)), shape (6, n) [m/rad, -]."""
    reduced_inertia: np.ndarray
    """H*, shape (n, n) [kg·m²]."""
    base_momentum_matrix: np.ndarray
    """H_s (eq. (2)), shape (6, 6)."""
    joint_momentum_matrix: np.ndarray
    """H_m (eq. (2)), shape (6, n)."""
    frame_position: np.ndarray
    """p_E, shape (3,) [m]."""
    frame_rotation: np.ndarray
    """A_E, shape (3, 3)."""


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula for a unit axis."""
    k = skew(axis)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


class ExplicitModel:
    """A robot described by its URDF, for the explicit formulas.

    Args:
        urdf_xml: URDF text; the root link is the base.
        frame: The controlled link (a URDF link name).
        joint_names: The arm joints in θ order.
    """

    def __init__(self, urdf_xml: str, frame: str, joint_names: tuple[str, ...]) -> None:
        urdf = yourdfpy.URDF.load(io.StringIO(urdf_xml), build_scene_graph=False, load_meshes=False)
        robot = urdf.robot
        self._frame = frame
        self._theta_index = {name: i for i, name in enumerate(joint_names)}
        self._n = len(joint_names)
        children = {joint.child for joint in robot.joints}
        (self._root,) = [link.name for link in robot.links if link.name not in children]
        by_parent: dict[str, list] = {}
        for joint in robot.joints:
            by_parent.setdefault(joint.parent, []).append(joint)
        self._joints = []  # topological order: each joint after the one that moves its parent
        pending = [self._root]
        while pending:
            link = pending.pop(0)
            for joint in by_parent.get(link, []):
                self._joints.append(joint)
                pending.append(joint.child)
        self._bodies = []  # (link name, mass, local CoM, local inertia about CoM)
        for link in robot.links:
            if link.inertial is not None and link.inertial.mass > 0.0:
                origin = np.eye(4) if link.inertial.origin is None else link.inertial.origin
                rotation = origin[:3, :3]
                inertia = rotation @ np.asarray(link.inertial.inertia) @ rotation.T
                self._bodies.append((link.name, link.inertial.mass, origin[:3, 3], inertia))

    def quantities(self, base_pose: Pose, theta: np.ndarray) -> ExplicitQuantities:
        """J*, H*, H_s, H_m and the frame pose at one configuration.

        Args:
            base_pose: Base placement in I.
            theta: Joint angles in the order given at construction [rad].
        """
        placement = {self._root: (base_pose.R, base_pose.p)}
        moved_by = {self._root: []}  # joint indices (in θ) moving each link
        axes = np.zeros((self._n, 3))
        positions = np.zeros((self._n, 3))
        for joint in self._joints:
            rotation, position = placement[joint.parent]
            origin = np.eye(4) if joint.origin is None else joint.origin
            joint_rotation = rotation @ origin[:3, :3]
            joint_position = position + rotation @ origin[:3, 3]
            supporting = list(moved_by[joint.parent])
            if joint.type in ("revolute", "continuous"):
                index = self._theta_index[joint.name]
                axis = np.asarray(joint.axis, dtype=float)
                axis = axis / np.linalg.norm(axis)
                axes[index] = joint_rotation @ axis
                positions[index] = joint_position
                joint_rotation = joint_rotation @ _rotation(axis, theta[index])
                supporting.append(index)
            placement[joint.child] = (joint_rotation, joint_position)
            moved_by[joint.child] = supporting

        n = self._n
        r0 = base_pose.p
        mass_matrix = np.zeros((6 + n, 6 + n))
        momentum = np.zeros((6, 6 + n))
        for link, mass, com_local, inertia_local in self._bodies:
            rotation, position = placement[link]
            com = position + rotation @ com_local
            inertia = rotation @ inertia_local @ rotation.T
            linear = np.zeros((3, 6 + n))
            angular = np.zeros((3, 6 + n))
            linear[:, :3] = np.eye(3)
            linear[:, 3:6] = -skew(com - r0)
            angular[:, 3:6] = np.eye(3)
            for j in moved_by[link]:
                linear[:, 6 + j] = np.cross(axes[j], com - positions[j])
                angular[:, 6 + j] = axes[j]
            mass_matrix += mass * linear.T @ linear + angular.T @ inertia @ angular
            momentum[:3] += mass * linear
            momentum[3:] += inertia @ angular + mass * skew(com) @ linear

        frame_rotation, frame_position = placement[self._frame]
        base_jacobian = np.eye(6)
        base_jacobian[:3, 3:] = -skew(frame_position - r0)
        joint_jacobian = np.zeros((6, n))
        for j in moved_by[self._frame]:
            joint_jacobian[:3, j] = np.cross(axes[j], frame_position - positions[j])
            joint_jacobian[3:, j] = axes[j]
        base_momentum, joint_momentum = momentum[:, :6], momentum[:, 6:]
        gjm = joint_jacobian - base_jacobian @ np.linalg.solve(base_momentum, joint_momentum)
        reduced = mass_matrix[6:, 6:] - mass_matrix[6:, :6] @ np.linalg.solve(
            mass_matrix[:6, :6], mass_matrix[:6, 6:]
        )
        return ExplicitQuantities(
            gjm, reduced, base_momentum, joint_momentum, frame_position, frame_rotation
        )
