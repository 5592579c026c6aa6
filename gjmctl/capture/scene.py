"""A robot and a free target in one Pinocchio model: the system a capture happens in.

The scene's model is the robot's tree (free-flyer base, then the arm) with the target's free
flyer appended to the universe, so ``q = [q_robot; p_T, quat_T]`` and
``v = [v_robot; v_T, ω_T]`` (:class:`~gjmctl.capture.target.FreeTarget`: body frame at the
target's centre of mass, twist in it). Until they touch, robot and target move apart; at
contact they exchange an impulse or forces, and the scene's momentum is what they share
(docs/theory.md#impact).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gjmctl.capture.target import FreeTarget, Momentum
from gjmctl.exceptions import StateError
from gjmctl.plant import PlantState
from gjmctl.robot import Robot


class CaptureScene:
    """A robot and a target in one model (module doc).

    Args:
        robot: The robot; its controlled frame is the hand that touches the target.
        target: The free target.

    Attributes:
        model: The joint model; data: its ``pin.Data``.
        hand: The index of the robot's controlled frame; target_frame: the target's.
        robot_q, robot_v: The robot's slices of ``q`` and ``v``.
    """

    def __init__(self, robot: Robot, target: FreeTarget) -> None:
        self.robot, self.target = robot, target
        self.model = pin.appendModel(robot.model, target.model(), 0, pin.SE3.Identity())
        self.model.name = f"{robot.name} and a {target.shape} target"
        self.model.gravity = pin.Motion.Zero()  # appendModel takes Pinocchio's default, −9.81 z
        self.data = self.model.createData()
        self.hand = self.model.getFrameId(robot.frame_name)
        self.target_frame = self.model.getFrameId("target")
        self.robot_q, self.robot_v = slice(0, robot.model.nq), slice(0, robot.model.nv)

    def state(self, robot: PlantState, target: PlantState) -> PlantState:
        """The scene's state from the robot's ``(q, v)`` and the target's (``FreeTarget.state``).

        Raises:
            StateError: A part has the wrong length.
        """
        for name, part, (nq, nv) in (
            ("robot", robot, (self.robot.model.nq, self.robot.model.nv)),
            ("target", target, (7, 6)),
        ):
            if np.shape(part.q) != (nq,) or np.shape(part.v) != (nv,):
                raise StateError(
                    f"the {name}'s state needs q of {nq} and v of {nv} numbers, got "
                    f"{np.shape(part.q)} and {np.shape(part.v)}"
                )
        return PlantState(np.concatenate([robot.q, target.q]), np.concatenate([robot.v, target.v]))

    def split(self, state: PlantState) -> tuple[PlantState, PlantState]:
        """The robot's and the target's parts of a scene state."""
        robot = PlantState(state.q[self.robot_q], state.v[self.robot_v])
        return robot, PlantState(state.q[self.robot.model.nq :], state.v[self.robot.model.nv :])

    def momentum(self, state: PlantState) -> Momentum:
        """The whole scene's linear momentum and angular momentum about the inertial origin."""
        centroidal = pin.computeCentroidalMomentum(self.model, self.data, state.q, state.v)
        centre = self.data.com[0]
        linear = centroidal.linear
        return Momentum(linear.copy(), centroidal.angular + np.cross(centre, linear))

    def kinetic_energy(self, state: PlantState) -> float:
        """½ vᵀ M(q) v of robot and target [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data, state.q, state.v))

    def point_jacobian(
        self, q: np.ndarray, point: np.ndarray, joint: int | None = None
    ) -> np.ndarray:
        """The relative point Jacobian J at ``point`` (inertial frame), shape (3, nv).

        J v is the velocity of the hand's material point at ``point`` relative to the
        target's material point there [m/s]. Each point moves as its body:
        v_p = v_F + ω_F × (p − p_F) for the frame F it is on.

        Args:
            q: The scene's configuration.
            point: The point, inertial frame [m].
            joint: The joint whose body the hand's point is on; by default the controlled
                frame's (a robot with two hands touches with either).
        """
        pin.computeJointJacobians(self.model, self.data, q)
        joint = self.model.frames[self.hand].parentJoint if joint is None else joint
        return self.relative_jacobian(point, joint)

    def relative_jacobian(self, point: np.ndarray, joint: int) -> np.ndarray:
        """:meth:`point_jacobian` at the joint Jacobians the scene's data already holds.

        For a caller that has run ``pin.computeJointJacobians`` at q once and needs the
        Jacobian at several points (a hand of several shapes, each overlapping the target).
        """
        target = self.model.frames[self.target_frame].parentJoint
        jacobian = np.zeros((3, self.model.nv))
        for body, sign in ((joint, 1.0), (target, -1.0)):
            full = pin.getJointJacobian(self.model, self.data, body, pin.LOCAL_WORLD_ALIGNED)
            lever = point - self.data.oMi[body].translation
            jacobian += sign * (full[:3] - pin.skew(lever) @ full[3:])
        return jacobian
