"""Each robot of a cooperative state seen as a single robot: its own q, v and momentum.

The record keeps, per robot h, its single-robot configuration
``q = [p_B, quat_B, θ]`` and velocity ``v = [v_B, ω_B, θ̇]`` (the base twist in the
base's LOCAL frame, a free flyer's v), so that playback and plots draw every robot
with its own model, and, on velocity servos, its momentum [P; L] about the inertial
origin (the observed wrench, docs/theory.md#observed-wrench). :func:`single_robot_states`
and :func:`robot_momenta` compute them in Python (the reference);
:class:`RobotViews` gets all of them from one call of ``gjmctl._native.RobotViews``
(one kinematics pass of the tree, one of each robot's model) where it is built
(``tests/test_coop_share_pass.py`` compares the two).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem
from gjmctl.native import compiled, model_arrays, warn_missing


class RobotStates(NamedTuple):
    """Every robot's own single-robot state at one cooperative state."""

    qs: list[np.ndarray]
    """q = [p_B, quat_B (x, y, z, w), θ] of each robot [m, -, rad]."""
    vs: list[np.ndarray]
    """v = [v_B, ω_B (base LOCAL frame), θ̇] of each robot [m/s, rad/s]."""
    momenta: np.ndarray
    """[P; L] of each robot, world axes, L about the inertial origin, shape (m, 6)
    [kg·m/s, kg·m²/s]."""


def single_robot_states(state: CoopState) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each robot's own single-robot ``q = [p_B, quat_B, θ]`` and ``v = [v_B, ω_B, θ̇]``.

    The base twist is in the base's LOCAL frame, as a free flyer's ``v``; these
    are what playback and plots draw with each robot's own model.
    """
    system = state.system
    model, data = system.model, system.data
    pin.forwardKinematics(model, data, state.q, state.v)
    pin.updateFramePlacements(model, data)
    qs, vs = [], []
    for branch, theta, rate in zip(system.branches, state.thetas, state.theta_dots, strict=True):
        single = branch.robot.model
        frame = single.frames[single.getFrameId(branch.robot.base_link)]
        root = data.oMf[branch.base_frame_id] * frame.placement.inverse()
        twist = frame.placement.act(
            pin.getFrameVelocity(model, data, branch.base_frame_id, pin.LOCAL)
        )
        qs.append(np.concatenate([pin.SE3ToXYZQUAT(root), theta]))
        vs.append(np.concatenate([twist.vector, rate]))
    return qs, vs


def robot_momenta(
    physical: CooperativeSystem, qs: list[np.ndarray], vs: list[np.ndarray]
) -> np.ndarray:
    """[P; L] of each robot of ``physical`` (its own model) at its q, v, shape (m, 6)."""
    return np.array(
        [
            np.concatenate(branch.robot.dynamics.state(q, v).momentum)
            for branch, q, v in zip(physical.branches, qs, vs, strict=True)
        ]
    )


class RobotViews:
    """Every robot's q, v and momentum at a cooperative state, in one compiled call.

    Args:
        system: The controllers' tree (the state's): where each robot's base is.
        physical: The tree whose robots' masses give the momenta (the plant's;
            the same as ``system`` unless its models are dispersed, §dispersion).
    """

    def __init__(self, system: CooperativeSystem, physical: CooperativeSystem) -> None:
        self.system, self.physical = system, physical
        model = system.model
        joints, placements = [], []
        for branch in system.branches:
            single = branch.robot.model
            own = single.frames[single.getFrameId(branch.robot.base_link)]
            frame = model.frames[branch.base_frame_id]
            joints.append(frame.parentJoint)
            placements.append((frame.placement * own.placement.inverse()).homogeneous)
        self.kernel = compiled.RobotViews(
            tree=model_arrays(model),
            robots=[model_arrays(branch.robot.model) for branch in physical.branches],
            base_joints=joints,
            base_placements=placements,
            v_indices=[list(branch.v_indices) for branch in system.branches],
        )
        """The compiled ``gjmctl._native.RobotViews``."""

    def __reduce__(self) -> tuple[type, tuple[CooperativeSystem, CooperativeSystem]]:
        """Pickled as its arguments: the compiled views are rebuilt where it is unpickled."""
        return RobotViews, (self.system, self.physical)

    def at(self, state: CoopState) -> RobotStates:
        """Every robot's own q, v and momentum at ``state``."""
        return RobotStates(*self.kernel.at(state.q, state.v))


def robot_views(system: CooperativeSystem, physical: CooperativeSystem) -> RobotViews | None:
    """The compiled :class:`RobotViews` where ``gjmctl._native`` is built, else ``None``."""
    if compiled is None:
        warn_missing()
        return None
    return RobotViews(system, physical)
