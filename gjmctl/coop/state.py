"""One state of the cooperative tree and its centralized quantities (§centralized-gjm)."""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import State


class CoopState:
    """One state of the cooperative tree and its centralized quantities.

    Build it with :meth:`CooperativeSystem.state` (zero momentum) or
    :meth:`CooperativeSystem.state_from_qv`.

    Attributes:
        system: The cooperative system.
        tree: The gjmctl :class:`~gjmctl.State` of the tree (root = object,
            controlled frame = point of interest): mass matrix, momentum, ...
    """

    def __init__(self, system: Any, tree: State) -> None:  # a CooperativeSystem
        self.system = system
        self.tree = tree

    @property
    def q(self) -> np.ndarray:
        """Tree configuration, shape (nq,)."""
        return self.tree.q

    @property
    def v(self) -> np.ndarray:
        """Tree velocity, shape (nv,)."""
        return self.tree.v

    @property
    def object_pose(self) -> pin.SE3:
        """Placement of the object frame (origin = object CoM) in I."""
        return pin.XYZQUATToSE3(self.q[:7])

    @cached_property
    def object_twist(self) -> np.ndarray:
        """ξ_0 = [v_0; ω_0] of the object CoM, world axes, shape (6,) [m/s, rad/s]."""
        rotation = self.object_pose.rotation
        return np.concatenate([rotation @ self.v[:3], rotation @ self.v[3:6]])

    @cached_property
    def thetas(self) -> list[np.ndarray]:
        """Joint angles θʰ of each robot, in its own order [rad]."""
        return self.system.joint_angles(self.q)

    @cached_property
    def theta_dots(self) -> list[np.ndarray]:
        """Joint rates θ̇ʰ of each robot, in its own order [rad/s]."""
        return self.system.split(self.v[6:])

    @cached_property
    def theta_dot_c(self) -> np.ndarray:
        """θ̇_c = [θ̇¹; …; θ̇ᴹ] (eq. (41)), shape (Σ n_h,) [rad/s]."""
        return np.concatenate(self.theta_dots)

    @cached_property
    def poi_twist(self) -> np.ndarray:
        """Point-of-interest twist ξ_int on the task rows, from forward kinematics."""
        return self.tree.frame_twist[list(self.system.rows)]

    @cached_property
    def centralized_gjm(self) -> np.ndarray:
        """Centralized GJM J_c (eq. (42)), columns in θ̇_c order; shape (rows, Σ n_h).

        Computed the gjmctl way on the tree: zero momentum of the whole
        system with the object as the root,
        ``J_c = J_poi,joints − J_poi,root M_rr⁻¹ M_rj``; the first term is zero
        because the point of interest is on the root body, so this is
        ``−J_cs H_cs⁻¹ H_cm`` of (42) in Pinocchio's coordinates.
        """
        return self.tree.gjm[:, self.system.column_order]

    def hand_pose(self, h: int) -> pin.SE3:
        """Placement of robot h's hand in I."""
        branch = self.system.branch(h)
        return self._frame_placement(branch.hand_frame_id)

    def base_pose(self, h: int) -> pin.SE3:
        """Placement of robot h's base in I."""
        branch = self.system.branch(h)
        return self._frame_placement(branch.base_frame_id)

    def base_twist(self, h: int) -> np.ndarray:
        """Twist of robot h's base in its LOCAL frame (a free flyer's v), shape (6,)."""
        branch = self.system.branch(h)
        model, data = self.system.model, self.system.data
        pin.forwardKinematics(model, data, self.q, self.v)
        return pin.getFrameVelocity(model, data, branch.base_frame_id, pin.LOCAL).vector.copy()

    def _frame_placement(self, frame_id: int) -> pin.SE3:
        model, data = self.system.model, self.system.data
        pin.forwardKinematics(model, data, self.q)
        return pin.updateFramePlacement(model, data, frame_id).copy()
