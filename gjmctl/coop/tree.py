"""One Pinocchio tree for M robots rigidly grasping one floating object (§coop-tree).

The closed chains robot–object–robot become a single open tree when the
**object is the root body** (free-flyer root joint) and every robot hangs from
it with its chain reversed: its hand is welded to the object at the grasp
pose, then come its links from the hand towards the base, and its base is a
free leaf (eqs. (41)–(43)). :func:`build_tree` builds it.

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
:class:`Branch` keeps the exact indices, and
:meth:`~gjmctl.coop.system.CooperativeSystem.stack` and
:meth:`~gjmctl.coop.system.CooperativeSystem.split` convert between per-robot
vectors (in each robot's own θ order) and the tree's joint vector.

Conventions: ``q = [p_0, quat_0 (x, y, z, w), joint angles]``,
``v = [v_0, ω_0 (object LOCAL frame), joint rates]``; the object frame's origin
is the object's CoM. Gravity is zero (A3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.grasp import ObjectBody
from gjmctl.exceptions import ModelError
from gjmctl.pose import Pose
from gjmctl.robot import Robot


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


class Tree(NamedTuple):
    """The cooperative tree and, per robot, its branch hung from a massless object."""

    model: pin.Model
    """The tree (free-flyer root = object, zero gravity)."""
    object_frame_id: int
    """Frame of the object body."""
    poi_frame_id: int
    """Frame of the point of interest."""
    branches: tuple[Branch, ...]
    """One :class:`Branch` per robot."""
    branch_models: list[pin.Model]
    """Per robot h, the tree of robot h alone below a *massless* object root
    (same joint order as in ``model``): H_hs, H_hm of eq. (43) come from it."""


def build_tree(robots: Sequence[Robot], obj: ObjectBody, grasps: Sequence[Pose], poi: Pose) -> Tree:
    """The tree rooted at the object with every robot's chain reversed (see the module doc).

    Args:
        robots: Robot h = ``robots[h]``, each a serial revolute arm whose
            controlled frame (the hand) is on its last joint.
        obj: The object (the root body's inertia).
        grasps: Pose of each robot's hand in the object frame.
        poi: Placement of the point of interest in the object frame.

    Raises:
        ModelError: A robot whose arm is not a serial chain of revolute joints
            ending at its controlled frame.
    """
    model = pin.Model()
    model.name = "cooperative"
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object_root")
    model.appendBodyToJoint(root, obj.spatial_inertia, pin.SE3.Identity())
    root_frame = model.addJointFrame(root, 0)
    object_frame_id = model.addBodyFrame("object", root, pin.SE3.Identity(), root_frame)
    poi_frame_id = model.addBodyFrame("poi", root, poi.to_se3(), object_frame_id)
    branches = []
    branch_models = []
    for h, (robot, grasp) in enumerate(zip(robots, grasps, strict=True)):
        branches.append(_add_branch(model, root, robot, grasp, h))
        alone = pin.Model()
        alone.name = f"r{h}_branch"
        alone_root = alone.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "object_root")
        alone.addJointFrame(alone_root, 0)
        _add_branch(alone, alone_root, robot, grasp, h)
        alone.gravity.setZero()
        branch_models.append(alone)
    model.gravity.setZero()
    return Tree(model, object_frame_id, poi_frame_id, tuple(branches), branch_models)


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
