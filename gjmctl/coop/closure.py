"""The team's grasp closing on a moving object: the plastic closure into the tree (§closure).

Before the grasp the object flies free, tumbling at the twist ξ⁻ (its centre's velocity and
its angular velocity), and the robots are at rest or, for a grasp closed during a run
(:mod:`gjmctl.coop.team_capture`), each moving at its own v_h. The grasp welds every hand
to the object at once; the weld's impulse is internal, so the momentum of every body
together is kept, and it is plastic: no body keeps a velocity the welds do not allow. Among
the motions of the cooperative tree (its velocity u, the object's twist then the joint
rates, :mod:`gjmctl.coop.system`) the one the impulse gives is the one nearest the motion
before in the kinetic-energy metric, and it has the generalized momentum of the motion
before:

    M(q) u⁺ = Σ_b J_bᵀ h_b⁻ = [I_o ξ⁻_o; 0] + Σ_h S_hᵀ M_h v_h,

h_b⁻ each body's momentum before (the object's I_o ξ⁻_o, its spatial inertia and twist in
its own frame), J_b the tree Jacobian of body b (the object's is [E 0], the tree's root),
M the tree's joint-space inertia; a robot's bodies together give S_hᵀ M_h v_h, with M_h its
own mass matrix and S_h the map from u to its own v (base twist, joint rates) that the
grasps impose; still robots add nothing. The tree's momentum after is every body's before;
the kinetic energy the closure takes is the energy before less ½ u⁺ᵀ M u⁺, never negative.
For one still robot this is the single robot's grasp
(:func:`gjmctl.capture.grasp.close_grasp`); ``tests/test_coop_closure.py`` checks it is.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.coop.robot_views import single_robot_states
from gjmctl.coop.system import CooperativeSystem
from gjmctl.dynamics import inverse_mass_matrix


class TeamClosure(NamedTuple):
    """The tree's velocity after the team's grasp closed on the moving object."""

    v: np.ndarray
    """u⁺: the object's twist (its frame, LOCAL) then the joint rates, tree order."""
    energy_lost: float
    """Kinetic energy the plastic closure took [J]."""
    object_twist: np.ndarray
    """The object's twist after, [v; ω] in world axes [m/s, rad/s]."""


def close_on_moving_object(
    tree: CooperativeSystem,
    q: np.ndarray,
    velocity: np.ndarray,
    spin: np.ndarray,
    robot_velocities: Sequence[np.ndarray] | None = None,
) -> TeamClosure:
    """The plastic closure of the team's grasp on the object at ``q`` (module doc).

    Args:
        tree: The cooperative tree (the grasps it holds are the welds).
        q: Its configuration at the closure.
        velocity: The object's centre's velocity before, world axes [m/s].
        spin: Its angular velocity before, world axes [rad/s].
        robot_velocities: Each robot's own v before (its base twist in the base frame, then
            θ̇: a free robot's), where they move; by default they are still.
    """
    model, data = tree.model, tree.model.createData()
    rotation = pin.XYZQUATToSE3(q[:7]).rotation
    before = np.concatenate([rotation.T @ np.asarray(velocity), rotation.T @ np.asarray(spin)])
    inertia = tree.obj.spatial_inertia.matrix()  # about the object's CoM, its frame
    momentum = np.zeros(model.nv)
    momentum[:6] = inertia @ before
    energy = 0.5 * float(before @ inertia @ before)
    if robot_velocities is not None:
        qs, _ = single_robot_states(tree.state_from_qv(q, np.zeros(model.nv)))
        for robot, q_h, v_h, seen in zip(
            tree.robots, qs, robot_velocities, robot_velocity_maps(tree, q), strict=True
        ):
            own = robot.model  # M_h v_h = RNEA(q, 0, v): no gravity, no bias at rest
            generalized = pin.rnea(own, own.createData(), q_h, np.zeros(own.nv), v_h)
            momentum += seen.T @ generalized  # S_hᵀ M_h v_h
            energy += 0.5 * float(v_h @ generalized)
    after = inverse_mass_matrix(model, data, q) @ momentum
    # ½ u⁺ᵀ M u⁺ = ½ u⁺ᵀ p, since M u⁺ = p
    lost = energy - 0.5 * float(after @ momentum)
    twist = np.concatenate([rotation @ after[:3], rotation @ after[3:6]])
    return TeamClosure(after, lost, twist)


def robot_velocity_maps(tree: CooperativeSystem, q: np.ndarray) -> list[np.ndarray]:
    """S_h for each robot: its own v (base twist, base frame; θ̇) = S_h u for the tree's u.

    The map is linear in u, so its columns are robot h's v at the tree's unit velocities
    (:func:`~gjmctl.coop.robot_views.single_robot_states`), shape (nv_h, nv) each.
    """
    columns = [
        single_robot_states(tree.state_from_qv(q, unit))[1] for unit in np.eye(tree.model.nv)
    ]
    return [np.column_stack(per_robot) for per_robot in zip(*columns, strict=True)]
