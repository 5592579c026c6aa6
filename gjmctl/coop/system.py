"""M robots rigidly holding one floating object, as one system (§cooperative).

:func:`assemble` checks the robots and grasps and builds a
:class:`CooperativeSystem`: the tree of :mod:`gjmctl.coop.tree` (object root,
every robot's chain reversed) with the conversions between per-robot vectors
and the tree's vectors, and the states of :mod:`gjmctl.coop.state`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from gjmctl.coop.grasp import GRASP_TOLERANCE, ObjectBody, check_grasp
from gjmctl.coop.state import CoopState
from gjmctl.coop.tree import Branch, build_tree
from gjmctl.dynamics_pass import DynamicsPass
from gjmctl.exceptions import GraspError, RobotIndexError, StateError, UnknownNameError
from gjmctl.pose import Pose
from gjmctl.robot import TASK_ROWS, Robot


class CooperativeSystem:
    """M robots rigidly holding one floating object, as one Pinocchio tree rooted at the object.

    Build it with :func:`assemble`.

    Attributes:
        robots: The single-robot models, robot h = ``robots[h]``.
        obj: The object.
        grasps: Pose of each robot's hand in the object frame.
        poi: Placement of the point of interest in the object frame.
        task: ``"planar"`` or ``"spatial"``; ``rows`` the kept twist rows.
        model: The tree (free-flyer root = object, zero gravity).
        data: Scratch data of ``model``.
        branches: One :class:`~gjmctl.coop.tree.Branch` per robot.
        object_frame_id: Frame of the object body; ``poi_frame_id`` the poi's.
        branch_models: Per robot h, the tree of robot h alone hanging from a
            *massless* object root (same joint order as in ``model``): the
            parameters H_hs, H_hm of eq. (43) come from it only.
    """

    def __init__(
        self,
        robots: Sequence[Robot],
        obj: ObjectBody,
        grasps: Sequence[Pose],
        poi: Pose,
        task: str,
    ) -> None:
        self.robots = tuple(robots)
        self.obj = obj
        self.grasps = tuple(grasps)
        self.poi = poi
        self.task = task
        self.rows = TASK_ROWS[task]
        tree = build_tree(self.robots, obj, self.grasps, poi)
        self.model = tree.model
        self.data = tree.model.createData()
        self.object_frame_id = tree.object_frame_id
        self.poi_frame_id = tree.poi_frame_id
        self.branches = tree.branches
        self.branch_models = tree.branch_models
        self.branch_datas = [m.createData() for m in self.branch_models]
        self.n = self.model.nv - 6
        self.dynamics = DynamicsPass(
            self.model, self.data, self.poi_frame_id, self.rows, "the cooperative tree"
        )
        """The tree's states, every quantity in one compiled call where it is built."""
        self.column_order = np.concatenate([np.asarray(b.v_indices) - 6 for b in self.branches])
        """Tree joint index (v index − 6) of each entry of θ̇_c."""

    def __repr__(self) -> str:
        names = ", ".join(robot.name for robot in self.robots)
        return f"CooperativeSystem(M={self.count}, robots=[{names}], task={self.task!r})"

    @property
    def count(self) -> int:
        """Number of robots M."""
        return len(self.branches)

    @property
    def total_mass(self) -> float:
        """Mass of the whole system [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def branch(self, h: int) -> Branch:
        """Robot h's :class:`~gjmctl.coop.tree.Branch`.

        Raises:
            RobotIndexError: ``h`` is not one of 0, …, M − 1 (the message lists them).
        """
        if isinstance(h, bool) or not isinstance(h, int | np.integer) or not 0 <= h < self.count:
            raise RobotIndexError(h, self.count)
        return self.branches[int(h)]

    def stack(self, per_robot: Sequence[np.ndarray], name: str = "joint vector") -> np.ndarray:
        """Tree joint vector (v order, length Σ n_h) from one vector per robot (θ order).

        Use it for joint rates, accelerations and torques alike.

        Raises:
            StateError: Wrong number of vectors, wrong lengths or non-finite values.
        """
        if len(per_robot) != self.count:
            raise StateError(
                f"{name}: need one vector per robot ({self.count}), got {len(per_robot)}"
            )
        out = np.empty(self.n)
        for branch, values in zip(self.branches, per_robot, strict=True):
            vector = np.asarray(values, dtype=float).reshape(-1)
            if vector.shape != (branch.n,) or not np.all(np.isfinite(vector)):
                raise StateError(
                    f"{name} of robot {branch.index} must be {branch.n} finite values, got {vector}"
                )
            out[np.asarray(branch.v_indices) - 6] = vector
        return out

    def split(self, joint_vector: np.ndarray) -> list[np.ndarray]:
        """Per-robot vectors (each in its robot's θ order) from a tree joint vector (v order)."""
        vector = np.asarray(joint_vector, dtype=float).reshape(-1)
        if vector.shape != (self.n,):
            raise StateError(f"joint vector must have {self.n} entries, got {vector.size}")
        return [vector[np.asarray(b.v_indices) - 6].copy() for b in self.branches]

    def joint_angles(self, q: np.ndarray) -> list[np.ndarray]:
        """Per-robot joint angles θʰ from a tree configuration [rad]."""
        q = np.asarray(q, dtype=float)
        return [q[list(b.q_indices)].copy() for b in self.branches]

    def configuration(
        self, object_pose: Pose | pin.SE3, thetas: Sequence[np.ndarray]
    ) -> np.ndarray:
        """Tree configuration ``q`` from the object pose and each robot's joint angles.

        Args:
            object_pose: Placement of the object frame (its CoM) in I.
            thetas: θʰ for h = 0 … M − 1, each in its robot's order [rad].
        """
        se3 = object_pose.to_se3() if isinstance(object_pose, Pose) else object_pose
        return np.concatenate([pin.SE3ToXYZQUAT(se3), self.stack(thetas, "theta")])

    def state(
        self,
        object_pose: Pose | pin.SE3,
        thetas: Sequence[np.ndarray],
        theta_dots: Sequence[np.ndarray] | None = None,
    ) -> CoopState:
        """The zero-momentum state (A2) with these joint angles and rates.

        The object twist is the one that makes the total momentum zero.

        Args:
            object_pose: Placement of the object frame in I.
            thetas: θʰ per robot [rad].
            theta_dots: θ̇ʰ per robot [rad/s]; default zero.
        """
        q = self.configuration(object_pose, thetas)
        rates = None if theta_dots is None else self.stack(theta_dots, "theta_dot")
        return CoopState(self, self.dynamics.state(q, theta_dot=rates))

    def state_from_qv(self, q: np.ndarray, v: np.ndarray) -> CoopState:
        """A state from a tree configuration and velocity (momentum not imposed)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        v = np.asarray(v, dtype=float).reshape(-1)
        if q.shape != (self.model.nq,) or v.shape != (self.model.nv,):
            raise StateError(
                f"q and v must have {self.model.nq} and {self.model.nv} entries, "
                f"got {q.size} and {v.size}"
            )
        return CoopState(self, self.dynamics.state(q, v))

    def branch_configuration(
        self, h: int, object_pose: Pose | pin.SE3, theta: np.ndarray
    ) -> np.ndarray:
        """Configuration of ``branch_models[h]``: object pose and robot h's angles only."""
        branch = self.branch(h)
        se3 = object_pose.to_se3() if isinstance(object_pose, Pose) else object_pose
        theta = np.asarray(theta, dtype=float).reshape(-1)
        if theta.shape != (branch.n,):
            raise StateError(f"theta of robot {h} must have {branch.n} entries, got {theta.size}")
        return np.concatenate([pin.SE3ToXYZQUAT(se3), theta[::-1]])


def assemble(
    robots: Sequence[Robot],
    obj: ObjectBody,
    grasps: Sequence[Pose],
    poi: Pose | None = None,
    task: str | None = None,
    tolerance: float = GRASP_TOLERANCE,
) -> CooperativeSystem:
    """Build the cooperative tree: object root, each robot's chain reversed (§coop-tree).

    Args:
        robots: M single-robot models (each a serial revolute arm whose
            controlled frame, the hand, is on its last joint).
        obj: The floating object.
        grasps: Pose of robot h's hand in the object frame, one per robot.
        poi: Point of interest in the object frame; default the object CoM
            with object axes.
        task: ``"planar"`` or ``"spatial"`` rows for ξ_int; default planar if
            every robot is planar, else spatial.
        tolerance: Allowed distance of a grasp point from the rim [m].

    Raises:
        GraspError: No robots, a different number of grasps and robots, or a
            grasp that does not put the hand on the object.
        UnknownNameError: Unknown task.
        ModelError: A robot whose arm is not a serial chain of revolute joints
            ending at its controlled frame.
    """
    robots = list(robots)
    grasps = list(grasps)
    if not robots:
        raise GraspError("a cooperative system needs at least one robot")
    if len(grasps) != len(robots):
        raise GraspError(
            f"need one grasp pose per robot: {len(robots)} robots, {len(grasps)} grasps"
        )
    for h, grasp in enumerate(grasps):
        if not isinstance(grasp, Pose):
            raise GraspError(
                f"grasp of robot {h} must be a gjmctl.Pose, got {type(grasp).__name__}"
            )
        check_grasp(obj, grasp, h, tolerance)
    if task is None:
        task = "planar" if all(robot.task == "planar" for robot in robots) else "spatial"
    if task not in TASK_ROWS:
        raise UnknownNameError("task", task, TASK_ROWS)
    return CooperativeSystem(robots, obj, grasps, poi if poi is not None else Pose(), task)
