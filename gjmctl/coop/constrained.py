"""The cooperative system as separate free bodies joined by rigid grasp constraints.

An independent check of the tree of :mod:`gjmctl.coop.tree`:
the object and every robot keep their own free-flyer root, exactly as
loaded (no reversal), all in one ``pin.Model``; each grasp is a
``pin.RigidConstraintModel`` of type ``CONTACT_6D`` between the robot's hand
(its last arm joint, at the hand's frame placement F) and the object (its root
joint, at the grasp pose G), i.e. ``oM_{hand joint} F = oM_object G``. The
accelerations come from ``pin.constraintDynamics`` (KKT system of the
constrained Lagrangian dynamics), with optional Baumgarte stabilization of
the constraint drift, ``ä_c = −K_p e − K_d ė`` (e: the 6-D placement error).

Layout: ``q = [q_object (7 numbers), q_robot0 (7 + n_0), q_robot1, …]`` and ``v``
likewise (each free flyer's twist in its LOCAL frame, then that robot's joint
rates in its own order).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.exceptions import StateError

#: Default Baumgarte gains (K_p [1/s²], K_d [1/s]) of the grasp constraints.
BAUMGARTE = (0.0, 0.0)


class RobotSlot(NamedTuple):
    """Where robot h lives in the constrained model."""

    root_joint: int
    """Joint index of the robot's base free flyer."""
    arm_joints: tuple[int, ...]
    """Joint indices of its arm joints, robot order."""
    q_slice: slice
    """Its block of ``q``: base pose (7 numbers) then θʰ."""
    v_slice: slice
    """Its block of ``v``: base twist (6 numbers) then θ̇ʰ."""
    hand_frame_id: int
    """Frame of its hand."""


class ConstrainedSystem:
    """Object and robots as separate free-flyer bodies with 6-D grasp constraints.

    Args:
        system: The cooperative system whose robots, object and grasps to use
            (its tree is not used).
        baumgarte: Baumgarte gains (K_p [1/s²], K_d [1/s]).
        accuracy: Accuracy of Pinocchio's proximal KKT solve.

    Attributes:
        model: One Pinocchio model with M + 1 free flyers (zero gravity).
        data: Its data.
        slots: One :class:`RobotSlot` per robot.
        constraint_models: The M grasp constraints.
        constraint_datas: Their data.
    """

    def __init__(
        self,
        system: CooperativeSystem,
        baumgarte: tuple[float, float] = BAUMGARTE,
        accuracy: float = 1e-12,
    ) -> None:
        self.system = system
        model = pin.Model()
        model.name = "cooperative_constrained"
        obj = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object_root")
        model.appendBodyToJoint(obj, system.obj.spatial_inertia, pin.SE3.Identity())
        self.object_frame_id = model.addBodyFrame(
            "object", obj, pin.SE3.Identity(), model.addJointFrame(obj, 0)
        )
        self.object_joint = obj
        slots = []
        for h, robot in enumerate(system.robots):
            single = robot.model
            prefix = f"r{h}/"
            ids = {0: 0}
            frames = {0: 0}
            for joint_id in range(1, single.njoints):
                parent_id = single.parents[joint_id]
                parent = ids[parent_id]
                ids[joint_id] = model.addJoint(
                    parent,
                    single.joints[joint_id],
                    single.jointPlacements[joint_id],
                    prefix + single.names[joint_id],
                )
                frames[joint_id] = model.addJointFrame(ids[joint_id], frames[parent_id])
                model.appendBodyToJoint(
                    ids[joint_id], single.inertias[joint_id], pin.SE3.Identity()
                )
            hand = single.frames[robot.frame_id]
            hand_id = model.addBodyFrame(
                prefix + robot.frame_name,
                ids[hand.parentJoint],
                hand.placement,
                frames[hand.parentJoint],
            )
            root = model.joints[ids[1]]
            last = model.joints[ids[single.njoints - 1]]
            slots.append(
                RobotSlot(
                    root_joint=ids[1],
                    arm_joints=tuple(ids[j] for j in range(2, single.njoints)),
                    q_slice=slice(root.idx_q, last.idx_q + last.nq),
                    v_slice=slice(root.idx_v, last.idx_v + last.nv),
                    hand_frame_id=hand_id,
                )
            )
        model.gravity.setZero()
        self.model = model
        self.data = model.createData()
        self.slots = tuple(slots)
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for h, slot in enumerate(slots):
            hand = model.frames[slot.hand_frame_id]
            constraint = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D,
                model,
                hand.parentJoint,
                hand.placement,
                obj,
                system.grasps[h].to_se3(),
                pin.LOCAL,
            )
            constraint.name = f"grasp{h}"
            gains = constraint.m_baumgarte_parameters
            gains.Kp, gains.Kd = float(baumgarte[0]), float(baumgarte[1])
            constraint.setBaumgarteCorrectorParameters(gains)
            self.constraint_models.append(constraint)
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for constraint in self.constraint_models:
            self.constraint_datas.append(constraint.createData())
        self.settings = pin.ProximalSettings(accuracy, 0.0, 50)
        pin.initConstraintDynamics(
            self.model, self.data, self.constraint_models, self.constraint_datas
        )

    def from_tree(self, state: CoopState) -> tuple[np.ndarray, np.ndarray]:
        """The constrained model's ``(q, v)`` of the same physical state as a tree state."""
        q = np.empty(self.model.nq)
        v = np.empty(self.model.nv)
        q[:7] = state.q[:7]
        v[:6] = state.v[:6]
        for h, slot in enumerate(self.slots):
            q_block = np.concatenate([pin.SE3ToXYZQUAT(state.base_pose(h)), state.thetas[h]])
            v_block = np.concatenate([state.base_twist(h), state.theta_dots[h]])
            q[slot.q_slice] = q_block
            v[slot.v_slice] = v_block
        return q, v

    def torque_vector(self, torques: Sequence[np.ndarray]) -> np.ndarray:
        """Generalized force vector from per-robot joint torques τʰ [N·m] (bases, object free)."""
        if len(torques) != len(self.slots):
            raise StateError(
                f"need one torque vector per robot ({len(self.slots)}), got {len(torques)}"
            )
        tau = np.zeros(self.model.nv)
        for slot, values in zip(self.slots, torques, strict=True):
            block = np.asarray(values, dtype=float).reshape(-1)
            start = slot.v_slice.start + 6
            if block.shape != (slot.v_slice.stop - start,):
                raise StateError(f"torque vector must have {slot.v_slice.stop - start} entries")
            tau[start : slot.v_slice.stop] = block
        return tau

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Constrained forward dynamics ``a = constraintDynamics(q, v, τ)``, shape (nv,)."""
        return pin.constraintDynamics(
            self.model,
            self.data,
            q,
            v,
            tau,
            self.constraint_models,
            self.constraint_datas,
            self.settings,
        ).copy()

    def constraint_error(self, q: np.ndarray) -> np.ndarray:
        """Grasp placement errors ‖log6(oM_hand⁻¹ oM_grasp)‖ per robot [m and rad mixed]."""
        pin.forwardKinematics(self.model, self.data, q)
        errors = []
        for constraint in self.constraint_models:
            c1 = self.data.oMi[constraint.joint1_id] * constraint.joint1_placement
            c2 = self.data.oMi[constraint.joint2_id] * constraint.joint2_placement
            errors.append(float(np.linalg.norm(pin.log6(c1.inverse() * c2).vector)))
        return np.asarray(errors)

    def object_pose(self, q: np.ndarray) -> pin.SE3:
        """Placement of the object in I."""
        return pin.XYZQUATToSE3(np.asarray(q)[:7])

    def joint_angles(self, q: np.ndarray) -> list[np.ndarray]:
        """θʰ per robot, robot order [rad]."""
        q = np.asarray(q)
        return [q[slot.q_slice][7:].copy() for slot in self.slots]

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Total [P; L] about the inertial origin, shape (6,) [kg·m/s, kg·m²/s]."""
        centroidal = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        linear = centroidal.linear.copy()
        return np.concatenate([linear, centroidal.angular + np.cross(self.data.com[0], linear)])
