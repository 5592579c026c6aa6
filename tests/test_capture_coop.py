"""The grasped target as the cooperative machinery's floating object: the same dynamics.

After the grasp closes, the capture package welds the box into the robot
(``grasped_robot``: the robot's URDF with the box as a link on the hand, rooted at the base).
The cooperative machinery models the same body the other way round: the box is the root
(``ObjectBody.box``), the robot hangs from it at the grasp pose with its chain reversed
(``gjmctl.coop.assemble``). The two share no dynamics code — a URDF's tree against the
reversed tree — so their joint accelerations under the same torques, at the same state just
after the grasp, agreeing to rounding checks both (and the box as a cooperative object).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gjmctl.capture.grasp import close_grasp, grasped_robot
from gjmctl.coop import ObjectBody, assemble
from gjmctl.pose import Pose
from tests.test_capture_grasp import SCENE, at_rest_beside_a_tumbling_box


def test_the_grasped_robot_is_the_cooperative_tree_of_one_robot_holding_the_box() -> None:
    grasp = close_grasp(SCENE, at_rest_beside_a_tumbling_box())
    held, state = grasped_robot(SCENE, grasp.after)
    model, data = held.model, held.model.createData()
    pin.forwardKinematics(model, data, state.q, state.v)
    pin.updateFramePlacements(model, data)
    box_frame, hand_frame = model.getFrameId("target"), held.frame_id
    box = data.oMf[box_frame].copy()
    box_twist = pin.getFrameVelocity(model, data, box_frame, pin.LOCAL).vector
    hand_in_box = box.actInv(data.oMf[hand_frame])
    size = SCENE.target.size
    tree = assemble(
        [SCENE.robot], ObjectBody.box(SCENE.target.mass, size),
        [Pose(hand_in_box.rotation, hand_in_box.translation)],
    )  # fmt: skip
    theta, rates = state.q[7:], state.v[6:]
    q_tree = tree.configuration(Pose(box.rotation, box.translation), [theta])
    v_tree = np.concatenate([box_twist, rates[::-1]])  # the box's own twist: momentum kept
    # the same motion: the hand where the URDF tree puts it, the momentum the same
    coop = tree.state_from_qv(q_tree, v_tree)
    grasped = held.state_from_qv(state.q, state.v)
    np.testing.assert_allclose(coop.tree.frame_pose.position, box.translation, atol=1e-12)
    for ours, theirs in zip(coop.tree.momentum, grasped.momentum, strict=True):
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-9)
    rng = np.random.default_rng(7)
    for _ in range(3):
        torque = rng.uniform(-50.0, 50.0, held.n)
        urdf_tree = pin.aba(model, data, state.q, state.v, np.concatenate([np.zeros(6), torque]))
        reversed_tree = pin.aba(
            tree.model, tree.data, q_tree, v_tree,
            np.concatenate([np.zeros(6), tree.stack([torque])]),
        )  # fmt: skip
        np.testing.assert_allclose(reversed_tree[6:][::-1], urdf_tree[6:], rtol=1e-9, atol=1e-9)
