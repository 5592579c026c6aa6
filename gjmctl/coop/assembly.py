"""One Pinocchio tree for M robots rigidly grasping one floating object (method.md §7).

The closed chains robot–object–robot become a single open tree when the
**object is the root body** (free-flyer root joint) and every robot hangs from
it with its chain reversed: its hand is welded to the object at the grasp
pose, then come its links from the hand towards the base, and its base is a
free leaf (method.md §7, (41)–(43)).

Reversing a chain
-----------------
In the single robot (Pinocchio conventions) link k's frame is
``oM_k = oM_{k−1} X_k exp(a_k θ_k)``, with ``X_k`` joint k's placement in
link k−1 and ``a_k`` its unit axis in joint k's frame. Solving for the parent,
``oM_{k−1} = oM_k exp(−a_k θ_k) X_k⁻¹``. So the reversed joint k

* sits at link k's frame (its placement in the parent body is ``X_{k+1}⁻¹``,
  or ``G F⁻¹`` for the joint next to the hand, ``G`` the grasp pose of the
  hand in the object frame and ``F`` the hand's placement in link n);
* turns about **−a_k**: the sign of the axis is flipped so that the tree's
  joint coordinate *is* the robot's joint angle θ_k (same zero, same sense).
  Its generalized force is then the robot's joint torque τ_k, with the same
  sign (the power τ_k θ̇_k is the same);
* carries link k−1, whose frame is ``X_k⁻¹`` in the reversed joint's frame;
  link k−1's inertia (Pinocchio's ``model.inertias``, with the fixed links
  merged in) is re-expressed there by ``appendBodyToJoint``.

Link n (the hand link) is welded to the object; the base ends up on the
reversed joint 1. Because Pinocchio orders the velocity vector from the root
outwards, robot h's rates appear in ``v`` in reverse order (θ̇_n first):
:class:`Branch` keeps the exact indices, and :meth:`CooperativeSystem.stack`
and :meth:`CooperativeSystem.split` convert between per-robot vectors (in each
robot's own θ order) and the tree's joint vector.

Conventions: ``q = [p_0, quat_0 (x, y, z, w), joint angles]``,
``v = [v_0, ω_0 (object LOCAL frame), joint rates]``; the object frame's origin
is the object's CoM. Gravity is zero (A3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import PLANAR_ROWS, SPATIAL_ROWS, State
from gjmctl.exceptions import GraspError, ModelError, RobotIndexError, StateError, UnknownNameError
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot

TASK_ROWS = {"spatial": SPATIAL_ROWS, "planar": PLANAR_ROWS}
#: Default distance [m] a grasp point may lie off the object's rim.
GRASP_TOLERANCE = 1e-3


@dataclass(frozen=True)
class ObjectBody:
    """The floating object: a rigid disc (axis = object z), CoM at the object frame origin.

    Attributes:
        mass: Mass m_0 [kg].
        inertia: Rotational inertia I_0 about the CoM in object axes [kg·m²]:
            principal moments ``(Ixx, Iyy, Izz)`` or a 3×3 tensor.
        radius: Disc radius [m]; grasp points must lie on its rim.
        thickness: Disc thickness along object z [m] (drawing and grasp check).
        color: RGBA colour for drawing.
    """

    mass: float
    inertia: tuple[float, float, float] | np.ndarray
    radius: float
    thickness: float = 0.1
    color: tuple[float, float, float, float] = (0.95, 0.55, 0.15, 0.85)

    def __post_init__(self) -> None:
        tensor = self.inertia_tensor
        if not (np.isfinite(self.mass) and self.mass > 0.0):
            raise ModelError(f"object mass must be positive and finite, got {self.mass} kg")
        if not (np.allclose(tensor, tensor.T) and np.linalg.eigvalsh(tensor).min() > 0.0):
            raise ModelError(
                f"object inertia must be symmetric positive definite, got {tensor.tolist()} kg·m²"
            )
        if not (self.radius > 0.0 and self.thickness >= 0.0):
            raise ModelError(
                f"object radius must be positive and thickness non-negative, got "
                f"{self.radius} m, {self.thickness} m"
            )

    @classmethod
    def disc(cls, mass: float, izz: float, diameter: float, thickness: float = 0.1) -> ObjectBody:
        """A thin disc as the paper gives it: mass [kg], Izz [kg·m²], diameter [m].

        Ixx = Iyy = Izz / 2 (thin-disc ratio; they do not enter planar motion).
        """
        return cls(mass, (izz / 2.0, izz / 2.0, izz), diameter / 2.0, thickness)

    @property
    def inertia_tensor(self) -> np.ndarray:
        """I_0 about the CoM in object axes, shape (3, 3) [kg·m²]."""
        values = np.asarray(self.inertia, dtype=float)
        return np.diag(values) if values.shape == (3,) else values.reshape(3, 3)

    @property
    def spatial_inertia(self) -> pin.Inertia:
        """Pinocchio inertia of the object in its own frame."""
        return pin.Inertia(float(self.mass), np.zeros(3), self.inertia_tensor)


#: The objects of the paper's robots-C experiments (method.md §8).
OBJECT_531 = ObjectBody.disc(mass=100.0, izz=106.2, diameter=3.0)
OBJECT_532 = ObjectBody.disc(mass=1200.0, izz=2400.0, diameter=4.0)


def rim_grasp(angle: float, radius: float, z: float = 0.0) -> Pose:
    """Hand pose on the disc rim, hand x axis pointing at the disc centre.

    This reproduces ``planar3.urdf``: there the object centre is one radius
    beyond the hand tip along the hand x axis, which is ``rim_grasp(π, r)``
    (hand axes parallel to the object axes).

    Args:
        angle: Polar angle of the grasp point in the object x–y plane [rad].
        radius: Disc radius [m].
        z: Height of the grasp point along the object axis [m].
    """
    rotation = pin.rpy.rpyToMatrix(0.0, 0.0, float(angle) + np.pi)
    return Pose(rotation, np.array([radius * np.cos(angle), radius * np.sin(angle), z]))


@dataclass(frozen=True)
class Branch:
    """Where robot h lives in the cooperative tree.

    Attributes:
        index: Robot index h (0-based).
        robot: The single-robot model the branch was built from.
        grasp: Pose of the robot's controlled frame (hand) in the object frame.
        joint_ids: Tree joint indices of the robot's arm joints, in robot θ order.
        v_indices: Index in the tree's ``v`` of each θ̇ʰ_i, in robot θ order.
        q_indices: Index in the tree's ``q`` of each θʰ_i, in robot θ order.
        v_range: The contiguous slice of ``v`` holding robot h's rates (they
            appear there in reverse order, θ̇ʰ_n first).
        hand_frame_id: Tree frame of the robot's hand (controlled frame).
        base_frame_id: Tree frame of the robot's base body.
        link_placements: For each joint index j of the *single-robot* model
            (1 = base), ``(tree joint, placement)`` of link j's frame in the tree.
    """

    index: int
    robot: Robot
    grasp: Pose
    joint_ids: tuple[int, ...]
    v_indices: tuple[int, ...]
    q_indices: tuple[int, ...]
    v_range: slice
    hand_frame_id: int
    base_frame_id: int
    link_placements: dict[int, tuple[int, pin.SE3]] = field(repr=False)

    @property
    def n(self) -> int:
        """Number of arm joints n_h."""
        return len(self.joint_ids)

    @property
    def prefix(self) -> str:
        """Name prefix of the robot's joints and frames in the tree (``r{h}/``)."""
        return f"r{self.index}/"


class CoopState:
    """One state of the cooperative tree and its centralized quantities.

    Build it with :meth:`CooperativeSystem.state` (zero momentum) or
    :meth:`CooperativeSystem.state_from_qv`.

    Attributes:
        system: The cooperative system.
        tree: The gjmctl :class:`~gjmctl.State` of the tree (root = object,
            controlled frame = point of interest): mass matrix, momentum, ...
    """

    def __init__(self, system: CooperativeSystem, tree: State) -> None:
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
        """θ̇_c = [θ̇¹; …; θ̇ᴹ] (method.md (41)), shape (Σ n_h,) [rad/s]."""
        return np.concatenate(self.theta_dots)

    @cached_property
    def poi_twist(self) -> np.ndarray:
        """Point-of-interest twist ξ_int on the task rows, from forward kinematics."""
        return self.tree.frame_twist[list(self.system.rows)]

    @cached_property
    def centralized_gjm(self) -> np.ndarray:
        """Centralized GJM J_c (method.md (42)), columns in θ̇_c order; shape (rows, Σ n_h).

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
        branches: One :class:`Branch` per robot.
        object_frame_id: Frame of the object body; ``poi_frame_id`` the poi's.
        branch_models: Per robot h, the tree of robot h alone hanging from a
            *massless* object root (same joint order as in ``model``): the
            parameters H_hs, H_hm of (43) come from it only.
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
        model = pin.Model()
        model.name = "cooperative"
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object_root")
        model.appendBodyToJoint(root, obj.spatial_inertia, pin.SE3.Identity())
        root_frame = model.addJointFrame(root, 0)
        self.object_frame_id = model.addBodyFrame("object", root, pin.SE3.Identity(), root_frame)
        self.poi_frame_id = model.addBodyFrame("poi", root, poi.to_se3(), self.object_frame_id)
        branches = []
        self.branch_models = []
        for h, (robot, grasp) in enumerate(zip(self.robots, self.grasps, strict=True)):
            branches.append(_add_branch(model, root, robot, grasp, h))
            alone = pin.Model()
            alone.name = f"r{h}_branch"
            alone_root = alone.addJoint(
                0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object_root"
            )
            alone.addJointFrame(alone_root, 0)
            _add_branch(alone, alone_root, robot, grasp, h)
            alone.gravity.setZero()
            self.branch_models.append(alone)
        model.gravity.setZero()
        self.model = model
        self.data = model.createData()
        self.branch_datas = [m.createData() for m in self.branch_models]
        self.branches = tuple(branches)
        self.n = model.nv - 6
        self.column_order = np.concatenate([np.asarray(b.v_indices) - 6 for b in branches])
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
        """Robot h's :class:`Branch`.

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
        return CoopState(
            self, State(self.model, self.data, self.poi_frame_id, self.rows, q, theta_dot=rates)
        )

    def state_from_qv(self, q: np.ndarray, v: np.ndarray) -> CoopState:
        """A state from a tree configuration and velocity (momentum not imposed)."""
        q = np.asarray(q, dtype=float).reshape(-1)
        v = np.asarray(v, dtype=float).reshape(-1)
        if q.shape != (self.model.nq,) or v.shape != (self.model.nv,):
            raise StateError(
                f"q and v must have {self.model.nq} and {self.model.nv} entries, "
                f"got {q.size} and {v.size}"
            )
        return CoopState(self, State(self.model, self.data, self.poi_frame_id, self.rows, q, v=v))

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

    def visual_model(self) -> pin.GeometryModel:
        """A Pinocchio visual geometry model of the tree (robots' URDF visuals plus the disc)."""
        geometry = pin.GeometryModel()
        import coal  # Pinocchio's collision library, needed only for drawing

        disc = pin.GeometryObject(
            "object_disc",
            1,
            self.object_frame_id,
            pin.SE3.Identity(),
            coal.Cylinder(self.obj.radius, max(self.obj.thickness, 1e-3)),
        )
        disc.meshColor = np.asarray(self.obj.color, dtype=float)
        geometry.addGeometryObject(disc)
        for branch in self.branches:
            robot = branch.robot
            source = pin.buildGeomFromUrdfString(
                robot.model, robot.urdf_xml, pin.GeometryType.VISUAL, None, list(robot.package_dirs)
            )
            for item in source.geometryObjects:
                joint, placement = branch.link_placements[item.parentJoint]
                copy = item.copy()
                copy.name = branch.prefix + item.name
                copy.parentJoint = joint
                copy.parentFrame = 0
                copy.placement = placement * item.placement
                geometry.addGeometryObject(copy)
        return geometry


def _joint_axis(model: pin.Model, joint_id: int, source: str) -> np.ndarray:
    """Unit axis a of a revolute joint in its own frame (angular part of its motion subspace)."""
    joint = model.joints[joint_id]
    if joint.nq != 1 or joint.nv != 1:
        raise ModelError(
            f"{source}: joint {model.names[joint_id]!r} ({joint.shortname()}) is not a "
            "one-DOF revolute joint; cooperative assembly needs revolute arm joints"
        )
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    column = pin.getJointJacobian(model, data, joint_id, pin.LOCAL)[:, joint.idx_v]
    if np.abs(column[:3]).max() > 1e-12 or abs(np.linalg.norm(column[3:]) - 1.0) > 1e-12:
        raise ModelError(
            f"{source}: joint {model.names[joint_id]!r} is not revolute about an axis "
            f"through its origin (motion subspace {column})"
        )
    return column[3:].copy()


def _add_branch(model: pin.Model, root: int, robot: Robot, grasp: Pose, h: int) -> Branch:
    """Append robot h's reversed chain to ``model`` below joint ``root`` (see the module doc)."""
    single = robot.model
    arm = list(range(2, single.njoints))
    source = robot.name
    for joint_id in arm:
        if single.parents[joint_id] != joint_id - 1:
            raise ModelError(
                f"{source}: cooperative assembly needs a serial arm; joint "
                f"{single.names[joint_id]!r} hangs from {single.names[single.parents[joint_id]]!r}"
            )
    hand = single.frames[robot.frame_id]
    if hand.parentJoint != single.njoints - 1:
        raise ModelError(
            f"{source}: the controlled frame {robot.frame_name!r} must be on the last arm "
            f"joint {single.names[single.njoints - 1]!r}, it is on "
            f"{single.names[hand.parentJoint]!r}"
        )
    prefix = f"r{h}/"
    last = arm[-1]
    link_placements: dict[int, tuple[int, pin.SE3]] = {}
    # Link n (the hand link) is welded to the object at G F⁻¹.
    placement = grasp.to_se3() * hand.placement.inverse()
    model.appendBodyToJoint(root, single.inertias[last], placement)
    link_placements[last] = (root, placement)
    parent = root
    lower = []
    upper = []
    new_ids = {}
    joint_frames = {root: model.getFrameId(model.names[root], pin.FrameType.JOINT)}
    for joint_id in reversed(arm):
        axis = _joint_axis(single, joint_id, source)
        new_id = model.addJoint(
            parent,
            pin.JointModelRevoluteUnaligned(-axis),  # −a: θ keeps the robot's sign
            placement,
            prefix + single.names[joint_id],
        )
        new_ids[joint_id] = new_id
        joint_frames[new_id] = model.addJointFrame(new_id, joint_frames[parent])
        idx_q = single.joints[joint_id].idx_q
        lower.append(single.lowerPositionLimit[idx_q])
        upper.append(single.upperPositionLimit[idx_q])
        child_placement = single.jointPlacements[joint_id].inverse()  # link k−1 in joint k'
        model.appendBodyToJoint(new_id, single.inertias[joint_id - 1], child_placement)
        link_placements[joint_id - 1] = (new_id, child_placement)
        parent, placement = new_id, child_placement
    low = model.lowerPositionLimit.copy()
    up = model.upperPositionLimit.copy()
    for joint_id, lo, hi in zip(reversed(arm), lower, upper, strict=True):
        idx = model.joints[new_ids[joint_id]].idx_q
        low[idx], up[idx] = lo, hi
    model.lowerPositionLimit = low
    model.upperPositionLimit = up
    frame_ids = {}
    for frame in single.frames:
        if frame.type != pin.FrameType.BODY:
            continue
        joint, link_placement = link_placements[frame.parentJoint]
        frame_ids[frame.name] = model.addBodyFrame(
            prefix + frame.name, joint, link_placement * frame.placement, joint_frames[joint]
        )
    joint_ids = tuple(new_ids[j] for j in arm)
    v_indices = tuple(model.joints[j].idx_v for j in joint_ids)
    q_indices = tuple(model.joints[j].idx_q for j in joint_ids)
    return Branch(
        index=h,
        robot=robot,
        grasp=grasp,
        joint_ids=joint_ids,
        v_indices=v_indices,
        q_indices=q_indices,
        v_range=slice(min(v_indices), max(v_indices) + 1),
        hand_frame_id=frame_ids[robot.frame_name],
        base_frame_id=frame_ids[robot.base_link],
        link_placements=link_placements,
    )


def check_grasp(obj: ObjectBody, grasp: Pose, h: int, tolerance: float = GRASP_TOLERANCE) -> None:
    """Check that a grasp puts robot h's hand on the disc's rim.

    The grasp point (the hand frame origin, in object coordinates) must lie
    within ``tolerance`` of the rim: radial distance in the object x–y plane
    within ``radius ± tolerance`` and height within ``thickness/2 + tolerance``.

    Raises:
        GraspError: The hand is off the object or inside it.
    """
    point = np.asarray(grasp.p, dtype=float)
    radial = float(np.hypot(point[0], point[1]))
    if abs(radial - obj.radius) > tolerance or abs(point[2]) > obj.thickness / 2 + tolerance:
        raise GraspError(
            f"grasp of robot {h} does not put the hand on the object: grasp point "
            f"{point.tolist()} m is {radial:.6g} m from the object axis and {point[2]:.6g} m "
            f"off its mid-plane; the rim is at radius {obj.radius:.6g} m (±{tolerance:g} m), "
            f"half-thickness {obj.thickness / 2:.6g} m"
        )


def assemble(
    robots: Sequence[Robot],
    obj: ObjectBody,
    grasps: Sequence[Pose],
    poi: Pose | None = None,
    task: str | None = None,
    tolerance: float = GRASP_TOLERANCE,
) -> CooperativeSystem:
    """Build the cooperative tree: object root, each robot's chain reversed (method.md §7).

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


class Ring(NamedTuple):
    """A generated ring of robots around one object (for benchmarks and demos)."""

    system: CooperativeSystem
    """The cooperative system."""
    thetas: list[np.ndarray]
    """Initial joint angles of each robot [rad]."""
    object_pose: Pose
    """Initial object pose (identity: object CoM at the origin)."""


def ring_of_robots(
    count: int,
    robot: str | Robot = "planar3_arm",
    obj: ObjectBody = OBJECT_531,
    theta: Sequence[float] = (-0.8, 1.5, 0.8),
) -> Ring:
    """M copies of one robot evenly spaced around a disc, hands on the rim pointing inwards.

    Robot h grasps at polar angle ``2π h / M`` (:func:`rim_grasp`); every
    robot starts at the same joint angles. For large M the robots' bodies
    overlap in space; the dynamics do not care (no collisions are modelled).

    Args:
        count: Number of robots M ≥ 1.
        robot: A bundled model name or a :class:`~gjmctl.Robot` (default: the
            paper's planar arm, robot B without the disc).
        obj: The object; default the 3.0 m, 100 kg disc of experiment 5.3.1.
        theta: Joint angles of every robot [rad].

    Raises:
        GraspError: ``count`` < 1.
    """
    if int(count) != count or count < 1:
        raise GraspError(f"a ring needs a positive whole number of robots, got {count}")
    model = load_robot(robot) if isinstance(robot, str) else robot
    grasps = [rim_grasp(2.0 * np.pi * h / count, obj.radius) for h in range(int(count))]
    system = assemble([model] * int(count), obj, grasps)
    thetas = [np.asarray(theta, dtype=float).copy() for _ in range(int(count))]
    return Ring(system, thetas, Pose())
